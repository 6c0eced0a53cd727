//! Large arrays beside a JSON document, as `.npy` files.
//!
//! Statistics and simulation states serialize with serde; their large arrays (the stacked
//! second-moment matrices of [`CovarianceStats`](crate::stats::CovarianceStats), buffers of
//! samples) would cost about 20 decimal digits each in JSON and a shortest-round-trip
//! formatting per number. Inside [`split`] they leave the document instead: the serializer
//! hands each array to a side table ([`put`]) and writes only its name; inside [`joined`]
//! the deserializer takes them back by name ([`take`]). Outside both, the same types
//! serialize every number inline, as plain JSON.
//!
//! The arrays are written as NPY version 1.0 ([`Array::encode`]): the 6-byte magic
//! `\x93NUMPY`, version `1 0`, a little-endian `u16` header length, a Python-literal header
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (B, M, M), }` padded with spaces to a
//! multiple of 64 bytes and ended by a newline, then the values in C order: `f64` as
//! little-endian IEEE 754 (`<f8`), counts as little-endian `u64` (`<u8`). A round trip gives
//! the same bits, NaNs and signed zeros included. [`Array::decode`] reads exactly what
//! `encode` writes (and what numpy writes for such arrays) and refuses a short or long
//! payload.
//!
//! [`fnv1a`] is the digest the run folder uses to detect edited or truncated files.
//!
//! # Example
//!
//! ```
//! use ar_core::npy::{self, Array};
//! use ar_core::stats::CovarianceStats;
//!
//! let mut s = CovarianceStats::new(3, 4);
//! for t in 0..10 {
//!     s.push(&[t as f64, 1.0 / (1.0 + t as f64), -(t as f64)]);
//! }
//! let (json, arrays) = npy::split(|| serde_json::to_string(&s).unwrap());
//! assert!(arrays.iter().any(|(name, a)| name == "stats0-m2" && a.shape == [2, 3, 3]));
//! let files: Vec<(String, Vec<u8>)> = arrays.iter().map(|(n, a)| (n.clone(), a.encode())).collect();
//! let back: Vec<(String, Array)> =
//!     files.iter().map(|(n, b)| (n.clone(), Array::decode(b).unwrap())).collect();
//! let t: CovarianceStats = npy::joined(back, || serde_json::from_str(&json).unwrap());
//! assert_eq!(serde_json::to_string(&t).unwrap(), serde_json::to_string(&s).unwrap());
//! ```

use crate::CoreError;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::ser::Serializer;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;

/// FNV-1a, 64 bits, as 16 hex digits: stable across platforms and releases.
pub fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The values of an [`Array`].
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// `<f8`: little-endian `f64`.
    F64(Vec<f64>),
    /// `<u8`: little-endian `u64`.
    U64(Vec<u64>),
}

/// An n-dimensional array in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Extent of each axis.
    pub shape: Vec<usize>,
    /// The values, `shape.iter().product()` of them.
    pub data: Data,
}

/// The magic string and version of the files [`Array::encode`] writes.
const MAGIC: &[u8] = b"\x93NUMPY\x01\x00";

fn bad(reason: impl Into<String>) -> CoreError {
    CoreError::Npy {
        reason: reason.into(),
    }
}

impl Array {
    /// An array of `f64`.
    ///
    /// # Panics
    /// If `data.len()` is not the product of `shape`.
    #[track_caller]
    pub fn f64(shape: Vec<usize>, data: Vec<f64>) -> Self {
        assert_eq!(shape.iter().product::<usize>(), data.len(), "array shape");
        Self {
            shape,
            data: Data::F64(data),
        }
    }

    /// An array of `u64`.
    ///
    /// # Panics
    /// If `data.len()` is not the product of `shape`.
    #[track_caller]
    pub fn u64(shape: Vec<usize>, data: Vec<u64>) -> Self {
        assert_eq!(shape.iter().product::<usize>(), data.len(), "array shape");
        Self {
            shape,
            data: Data::U64(data),
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match &self.data {
            Data::F64(v) => v.len(),
            Data::U64(v) => v.len(),
        }
    }

    /// Whether it holds no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The numpy type string: `<f8` or `<u8`.
    pub fn dtype(&self) -> &'static str {
        match self.data {
            Data::F64(_) => "<f8",
            Data::U64(_) => "<u8",
        }
    }

    /// The header dictionary, without padding.
    fn header(&self) -> String {
        let dims: Vec<String> = self.shape.iter().map(|d| d.to_string()).collect();
        let shape = match dims.len() {
            1 => format!("({},)", dims[0]),
            _ => format!("({})", dims.join(", ")),
        };
        format!(
            "{{'descr': '{}', 'fortran_order': False, 'shape': {shape}, }}",
            self.dtype()
        )
    }

    /// The bytes of a `.npy` file (version 1.0) holding the array.
    pub fn encode(&self) -> Vec<u8> {
        let mut h = self.header();
        // Magic (8) + length (2) + header + newline, to a multiple of 64 bytes.
        let unpadded = MAGIC.len() + 2 + h.len() + 1;
        h.extend(std::iter::repeat_n(
            ' ',
            unpadded.next_multiple_of(64) - unpadded,
        ));
        h.push('\n');
        let hlen = u16::try_from(h.len()).expect("a header of a few dozen bytes");
        let mut out = Vec::with_capacity(MAGIC.len() + 2 + h.len() + 8 * self.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&hlen.to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        match &self.data {
            Data::F64(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Data::U64(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        out
    }

    /// Read the bytes of a `.npy` file of little-endian `f64` or `u64` in C order.
    ///
    /// # Errors
    /// [`CoreError::Npy`] for another format, type or order, or a payload that is not
    /// exactly the header's shape (a truncated or extended file).
    pub fn decode(bytes: &[u8]) -> Result<Self, CoreError> {
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return Err(bad("no .npy magic string"));
        }
        let (hlen, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
            2 | 3 if bytes.len() >= 12 => (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            ),
            v => return Err(bad(format!("unknown .npy version {v}"))),
        };
        let end = start
            .checked_add(hlen)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| bad("the header is cut short"))?;
        let header =
            std::str::from_utf8(&bytes[start..end]).map_err(|_| bad("the header is not text"))?;
        let value = |key: &str| -> Result<&str, CoreError> {
            let k = format!("'{key}':");
            let at = header
                .find(&k)
                .ok_or_else(|| bad(format!("the header has no {key}")))?;
            Ok(header[at + k.len()..].trim_start())
        };
        let descr = value("descr")?;
        let f64s = if descr.starts_with("'<f8'") {
            true
        } else if descr.starts_with("'<u8'") {
            false
        } else {
            return Err(bad("only little-endian f64 (<f8) and u64 (<u8) are read"));
        };
        if !value("fortran_order")?.starts_with("False") {
            return Err(bad("only C order is read"));
        }
        let shape_text = value("shape")?;
        let close = shape_text
            .find(')')
            .filter(|_| shape_text.starts_with('('))
            .ok_or_else(|| bad("the shape is not a tuple"))?;
        let shape = shape_text[1..close]
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<usize>()
                    .map_err(|_| bad("the shape is not a tuple"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let n = shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| bad("the shape overflows"))?;
        let payload = &bytes[end..];
        if Some(payload.len()) != n.checked_mul(8) {
            return Err(bad(format!(
                "{} bytes of data for shape {shape:?}, which needs {}",
                payload.len(),
                n.saturating_mul(8)
            )));
        }
        let words = payload.chunks_exact(8).map(|c| {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            w
        });
        let data = if f64s {
            Data::F64(words.map(f64::from_le_bytes).collect())
        } else {
            Data::U64(words.map(u64::from_le_bytes).collect())
        };
        Ok(Self { shape, data })
    }
}

/// An array file beside a JSON document, as the document lists it: enough to refuse a
/// missing, edited, truncated or swapped file before its numbers are used.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArrayFile {
    /// The file name, in the document's folder.
    pub file: String,
    /// The array's name in the document (`stats0-m2`).
    pub name: String,
    /// Numpy type: `<f8` or `<u8`.
    pub dtype: String,
    /// Extent of each axis.
    pub shape: Vec<usize>,
    /// Length of the file in bytes.
    pub bytes: u64,
    /// [`fnv1a`] of the file.
    pub digest: String,
}

impl ArrayFile {
    /// The listing of `array`, named `name` in its document and stored in `file`, and the
    /// bytes of that file.
    pub fn encode(file: String, name: String, array: &Array) -> (Self, Vec<u8>) {
        let bytes = array.encode();
        let f = Self {
            file,
            name,
            dtype: array.dtype().into(),
            shape: array.shape.clone(),
            bytes: bytes.len() as u64,
            digest: fnv1a(&bytes),
        };
        (f, bytes)
    }

    /// The array in `bytes`, read from the listed file: its length and digest, then its type
    /// and shape are checked against the listing.
    ///
    /// # Errors
    /// [`CoreError::ArrayFile`] for a file that does not match its listing, [`CoreError::Npy`]
    /// for one that is not a `.npy` array.
    pub fn check(&self, bytes: &[u8]) -> Result<Array, CoreError> {
        if bytes.len() as u64 != self.bytes || fnv1a(bytes) != self.digest {
            return Err(CoreError::ArrayFile {
                reason: format!(
                    "{} bytes that do not match the {} bytes and the digest listed (the file was edited, truncated or replaced)",
                    bytes.len(),
                    self.bytes
                ),
            });
        }
        let a = Array::decode(bytes)?;
        if a.dtype() != self.dtype || a.shape != self.shape {
            return Err(CoreError::ArrayFile {
                reason: format!(
                    "{} of shape {:?}, listed as {} of shape {:?}",
                    a.dtype(),
                    a.shape,
                    self.dtype,
                    self.shape
                ),
            });
        }
        Ok(a)
    }
}

/// The side table of [`split`] or [`joined`] on this thread.
enum Table {
    /// Arrays handed over by serializers, and how many names each prefix has used.
    Out {
        arrays: Vec<(String, Array)>,
        used: HashMap<String, usize>,
    },
    /// Arrays waiting for deserializers.
    In(HashMap<String, Array>),
}

thread_local! {
    static TABLE: RefCell<Option<Table>> = const { RefCell::new(None) };
}

/// Restores the table found on entry (also on a panic).
struct Scope {
    outer: Option<Table>,
    left: bool,
}

impl Scope {
    fn enter(t: Table) -> Self {
        Self {
            outer: TABLE.with(|c| c.replace(Some(t))),
            left: false,
        }
    }

    fn leave(mut self) -> Option<Table> {
        self.left = true;
        TABLE.with(|c| c.replace(self.outer.take()))
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        if !self.left {
            let outer = self.outer.take();
            TABLE.with(|c| c.replace(outer));
        }
    }
}

/// Run `f` (a serialization) with a side table: the large arrays of the types that support
/// it go to the table instead of the document. Returns `f`'s value and the arrays, named in
/// the order they were serialized (`stats0-m2`, `stats0-means`, `stats1-m2`, ...).
pub fn split<T>(f: impl FnOnce() -> T) -> (T, Vec<(String, Array)>) {
    let scope = Scope::enter(Table::Out {
        arrays: Vec::new(),
        used: HashMap::new(),
    });
    let v = f();
    match scope.leave() {
        Some(Table::Out { arrays, .. }) => (v, arrays),
        _ => (v, Vec::new()),
    }
}

/// Run `f` (a deserialization of a document written inside [`split`]) with `arrays` to take
/// the named arrays from.
pub fn joined<T>(arrays: Vec<(String, Array)>, f: impl FnOnce() -> T) -> T {
    let scope = Scope::enter(Table::In(arrays.into_iter().collect()));
    let v = f();
    drop(scope.leave());
    v
}

/// Whether a [`split`] is collecting arrays on this thread.
pub fn splitting() -> bool {
    TABLE.with(|c| matches!(*c.borrow(), Some(Table::Out { .. })))
}

/// A fresh name for a group of arrays, `PREFIX` and a counter (`stats0`, `stats1`, ...), when
/// a [`split`] is collecting; `None` otherwise.
pub fn group(prefix: &str) -> Option<String> {
    TABLE.with(|c| match &mut *c.borrow_mut() {
        Some(Table::Out { used, .. }) => {
            let k = used.entry(prefix.to_owned()).or_insert(0);
            let name = format!("{prefix}{k}");
            *k += 1;
            Some(name)
        }
        _ => None,
    })
}

/// Hand `array` to the [`split`] collecting on this thread under `name`.
///
/// # Panics
/// Outside a [`split`].
#[track_caller]
pub fn put(name: String, array: Array) {
    TABLE.with(|c| match &mut *c.borrow_mut() {
        Some(Table::Out { arrays, .. }) => arrays.push((name, array)),
        _ => panic!("npy::put outside npy::split"),
    });
}

/// Take the array `name` from the [`joined`] table on this thread.
///
/// # Errors
/// A serde error naming the array when there is no table or no such array.
pub fn take<E: de::Error>(name: &str) -> Result<Array, E> {
    TABLE.with(|c| match &mut *c.borrow_mut() {
        Some(Table::In(t)) => t
            .remove(name)
            .ok_or_else(|| E::custom(format!("array {name} is missing"))),
        _ => Err(E::custom(format!(
            "array {name} is stored beside the document, which was read without its arrays"
        ))),
    })
}

/// Take the `f64` array `name` of shape `shape` (see [`take`]).
///
/// # Errors
/// As [`take`], and for another type or shape.
pub fn take_f64<E: de::Error>(name: &str, shape: &[usize]) -> Result<Vec<f64>, E> {
    match take::<E>(name)? {
        Array {
            shape: s,
            data: Data::F64(v),
        } if s == shape => Ok(v),
        a => Err(E::custom(format!(
            "array {name} is {} of shape {:?}, expected <f8 of shape {shape:?}",
            a.dtype(),
            a.shape
        ))),
    }
}

/// A `Vec<f64>` field that moves to the side table inside [`split`] (a non-empty vector
/// becomes the name `arrayK`, a 1-D array) and is written inline otherwise:
/// `#[serde(with = "ar_core::npy::vec_f64")]`.
pub mod vec_f64 {
    use super::*;

    /// Serialize the vector or its name.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        match (v.is_empty(), group("array")) {
            (false, Some(name)) => {
                put(name.clone(), Array::f64(vec![v.len()], v.to_vec()));
                s.serialize_str(&name)
            }
            _ => s.collect_seq(v),
        }
    }

    /// The inline numbers, or the array of the name.
    ///
    /// # Errors
    /// The deserializer's, and [`take`]'s.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        d.deserialize_any(InlineOrNamed)
    }
}

/// Accepts a sequence of numbers or the name of an `f64` array (its values in C order).
struct InlineOrNamed;

impl<'de> Visitor<'de> for InlineOrNamed {
    type Value = Vec<f64>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of numbers or the name of an array")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
        let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0));
        while let Some(x) = seq.next_element()? {
            v.push(x);
        }
        Ok(v)
    }

    fn visit_str<E: de::Error>(self, name: &str) -> Result<Vec<f64>, E> {
        match take::<E>(name)? {
            Array {
                data: Data::F64(v), ..
            } => Ok(v),
            a => Err(E::custom(format!(
                "array {name} is {}, expected <f8",
                a.dtype()
            ))),
        }
    }
}

#[cfg(test)]
mod tests;
