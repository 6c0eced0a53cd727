//! `shard.json` and its arrays: everything needed to merge a run with others over other
//! replica slices, sealed with digests, and the merge that checks and combines shards.
//!
//! A shard is `shard.json`, a small JSON document (version, format, config, seed, replica
//! range, steps, the scalar counters and mass books of the statistics), and beside it one
//! `.npy` file per large array of the statistics ([`ar_core::npy`]): `shard-statsK-m2.npy`
//! (the centred second moments of the `B` batches of statistics `K`, `B x M x M` `f64`),
//! `shard-statsK-means.npy` (`B x M`), and `shard-arrayK.npy` for other arrays (the lag
//! ring). Statistics are numbered in the order the run result holds them: densities,
//! velocities, each lag's densities and velocities, the spectrum. `shard.json` lists every
//! array file with its type, shape, length and [`fnv1a`] digest, and carries a digest of
//! its own contents, so an edited, truncated, missing or swapped file is refused by name.
//!
//! In memory (the Python package's workers) a shard is one blob ([`Shard::to_bytes`]): the
//! bytes of `shard.json` followed by its array files in the order it lists them.

use crate::config::{Config, ConfigError, System};
use crate::run::RunResult;
use crate::run_dir::fnv1a;
use ar_core::npy;
use ar_driver::Plan;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Format of `shard.json`: 2 puts the large arrays into `.npy` files beside it; 1 added
/// the digest and this field.
pub const SHARD_FORMAT: u32 = 2;

/// Everything needed to merge a run with others: written as `shard.json` and its array
/// files by every run.
#[derive(Debug, Clone)]
pub struct Shard {
    /// arsim version that wrote it.
    pub version: String,
    /// The parsed config.
    pub config: Config,
    /// Master seed.
    pub seed: u64,
    /// Replica slice `[start, end)`.
    pub replicas: [u64; 2],
    /// Measured steps per replica.
    pub steps: u64,
    /// The raw statistics (batches), mergeable.
    pub result: RunResult,
    /// Layout of the files ([`SHARD_FORMAT`]).
    pub format: u32,
    /// The digest of the `shard.json` it was read from (empty for a shard made in memory).
    pub digest: String,
    /// [`Shard::result_digest`], once computed (or read).
    statistics: OnceLock<String>,
}

pub use ar_core::npy::ArrayFile;

/// `shard.json` as written: the statistics with their large arrays replaced by names.
#[derive(Serialize, Deserialize)]
struct Head {
    version: String,
    format: u32,
    config: Config,
    seed: u64,
    replicas: [u64; 2],
    steps: u64,
    result: serde_json::Value,
    arrays: Vec<ArrayFile>,
    digest: String,
}

impl Head {
    /// The digest of its contents (the head with an empty digest).
    fn content_digest(&mut self) -> String {
        let d = std::mem::take(&mut self.digest);
        let h = fnv1a(
            serde_json::to_string(self)
                .expect("a shard head serializes")
                .as_bytes(),
        );
        self.digest = d;
        h
    }

    /// [`fnv1a`] of the statistics: the document and the digests of its arrays.
    fn statistics_digest(&self) -> String {
        let mut s = serde_json::to_string(&self.result).expect("statistics serialize");
        for a in &self.arrays {
            s.push_str(&a.digest);
        }
        fnv1a(s.as_bytes())
    }
}

/// What every shard file opens with, read first so that a shard of another format is
/// refused before its layout is interpreted.
#[derive(Deserialize)]
struct Stamp {
    #[serde(default)]
    version: String,
    #[serde(default)]
    format: u32,
}

/// A shard as files: `shard.json`'s bytes and the array files in the order it lists them.
struct Encoded {
    head: Head,
    json: Vec<u8>,
    arrays: Vec<(String, Vec<u8>)>,
}

/// The mergeable record of a run (`shard.json` and its arrays).
pub fn shard(cfg: &Config, opt: &Plan, res: &RunResult) -> Shard {
    Shard {
        version: env!("CARGO_PKG_VERSION").into(),
        config: cfg.clone(),
        seed: opt.seed,
        replicas: [opt.replicas.start, opt.replicas.end],
        steps: opt.steps,
        result: res.clone(),
        format: SHARD_FORMAT,
        digest: String::new(),
        statistics: OnceLock::new(),
    }
}

impl Shard {
    fn encode(&self) -> Encoded {
        let (result, arrays) = npy::split(|| serde_json::to_value(&self.result));
        let result = result.expect("statistics serialize");
        let arrays: Vec<(ArrayFile, Vec<u8>)> = arrays
            .into_iter()
            .map(|(name, a)| ArrayFile::encode(format!("shard-{name}.npy"), name, &a))
            .collect();
        let mut head = Head {
            version: self.version.clone(),
            format: self.format,
            config: self.config.clone(),
            seed: self.seed,
            replicas: self.replicas,
            steps: self.steps,
            result,
            arrays: arrays.iter().map(|(f, _)| f.clone()).collect(),
            digest: String::new(),
        };
        head.digest = head.content_digest();
        let json = serde_json::to_vec(&head).expect("a shard head serializes");
        let arrays = arrays.into_iter().map(|(f, b)| (f.file, b)).collect();
        Encoded { head, json, arrays }
    }

    /// The files of the shard: its arrays (`shard-NAME.npy`), then `shard.json`.
    pub fn files(&self) -> Vec<(String, Vec<u8>)> {
        let e = self.encode();
        let _ = self.statistics.set(e.head.statistics_digest());
        let mut out = e.arrays;
        out.push(("shard.json".into(), e.json));
        out
    }

    /// The shard as one blob: the bytes of `shard.json`, then its array files in the order
    /// it lists them (what the Python package hands between workers; [`parse_shard_bytes`]
    /// reads it).
    pub fn to_bytes(&self) -> Vec<u8> {
        let e = self.encode();
        let _ = self.statistics.set(e.head.statistics_digest());
        let mut out = e.json;
        for (_, b) in &e.arrays {
            out.extend_from_slice(b);
        }
        out
    }

    /// Check the replica range of a shard read from `path` against the replicas its
    /// statistics hold (its version, format and digests are checked as it is read).
    ///
    /// # Errors
    /// [`ConfigError`] naming the file.
    pub fn verify(&self, path: &Path) -> Result<(), ConfigError> {
        let [a, b] = self.replicas;
        let held = self.result.balances.len() as u64;
        if a >= b || b - a != held {
            return Err(ConfigError(format!(
                "shard {}: replicas {a}..{b} but its statistics hold {held} replicas; refusing to merge",
                path.display()
            )));
        }
        Ok(())
    }

    /// [`fnv1a`] of the statistics alone (the document and the digests of its arrays):
    /// equal for a copy of a shard under another name or replica range.
    pub fn result_digest(&self) -> String {
        self.statistics
            .get_or_init(|| self.encode().head.statistics_digest())
            .clone()
    }
}

/// Read a shard from `json` (the bytes of `shard.json`, `name` says where it came from) and
/// `fetch`, which gives the bytes of each array file it lists: check the version and format,
/// the digest of `shard.json`, the length, digest, type and shape of every array, and the
/// replica range ([`Shard::verify`]).
fn decode<'a>(
    name: &Path,
    json: &[u8],
    mut fetch: impl FnMut(&ArrayFile) -> Result<Cow<'a, [u8]>, ConfigError>,
) -> Result<Shard, ConfigError> {
    let bad = |why: String| {
        ConfigError(format!(
            "shard {}: {why}; refusing to merge",
            name.display()
        ))
    };
    let not_shard = |e: serde_json::Error| {
        ConfigError(format!("shard {} is not a shard file: {e}", name.display()))
    };
    let stamp: Stamp = serde_json::from_slice(json).map_err(not_shard)?;
    let version = env!("CARGO_PKG_VERSION");
    if stamp.format != SHARD_FORMAT || stamp.version != version {
        return Err(bad(format!(
            "written by arsim {} in shard format {}, this arsim {version} merges format {SHARD_FORMAT} (statistics in .npy files beside shard.json): run that shard again with this arsim",
            stamp.version, stamp.format
        )));
    }
    let mut head: Head = serde_json::from_slice(json).map_err(not_shard)?;
    let own = head.content_digest();
    if head.digest != own {
        return Err(bad(
            "its contents do not match its digest (the file was edited)".into(),
        ));
    }
    let mut arrays = Vec::with_capacity(head.arrays.len());
    for f in &head.arrays {
        let bytes = fetch(f)?;
        let a = f
            .check(&bytes)
            .map_err(|e| bad(format!("array file {}: {e}", f.file)))?;
        arrays.push((f.name.clone(), a));
    }
    let statistics = head.statistics_digest();
    let value = std::mem::take(&mut head.result);
    let result: RunResult = npy::joined(arrays, || serde_json::from_value(value))
        .map_err(|e| bad(format!("damaged statistics: {e}")))?;
    let s = Shard {
        version: head.version,
        config: head.config,
        seed: head.seed,
        replicas: head.replicas,
        steps: head.steps,
        result,
        format: head.format,
        digest: head.digest,
        statistics: OnceLock::from(statistics),
    };
    s.verify(name)?;
    Ok(s)
}

/// Read and check the shard in folder `dir`: `shard.json` and the array files it lists
/// (see [`Shard`]).
///
/// # Errors
/// [`ConfigError`] (one line naming the file) for a missing, unreadable, edited or
/// truncated file, another version or format, or a replica range its statistics do not
/// hold.
pub fn read_shard(dir: &Path) -> Result<Shard, ConfigError> {
    let p = dir.join("shard.json");
    let json = std::fs::read(&p)
        .map_err(|e| ConfigError(format!("cannot read shard {}: {e}", p.display())))?;
    decode(&p, &json, |f| {
        let a = dir.join(&f.file);
        if f.file.contains(['/', '\\']) || f.file.starts_with('.') {
            return Err(ConfigError(format!(
                "shard {}: array file {:?} is not a file name; refusing to merge",
                p.display(),
                f.file
            )));
        }
        std::fs::read(&a).map(Cow::Owned).map_err(|e| {
            ConfigError(format!(
                "cannot read shard array {}: {e}; refusing to merge",
                a.display()
            ))
        })
    })
}

/// Read and check a shard blob ([`Shard::to_bytes`]; `name` says where it came from in the
/// errors): as [`read_shard`], with the array files taken in turn from after `shard.json`.
///
/// # Errors
/// As [`read_shard`], and for a blob cut short or with bytes left over.
pub fn parse_shard_bytes(name: &Path, bytes: &[u8]) -> Result<Shard, ConfigError> {
    let mut values =
        serde_json::Deserializer::from_slice(bytes).into_iter::<serde::de::IgnoredAny>();
    if let Some(Err(e)) = values.next() {
        return Err(ConfigError(format!(
            "shard {} is not a shard file: {e}",
            name.display()
        )));
    }
    let end = values.byte_offset();
    let (json, mut rest) = bytes.split_at(end);
    while let [b, tail @ ..] = rest {
        if !b.is_ascii_whitespace() {
            break;
        }
        rest = tail;
    }
    let s = decode(name, json, |f| {
        let n = usize::try_from(f.bytes).unwrap_or(usize::MAX);
        if rest.len() < n {
            return Err(ConfigError(format!(
                "shard {}: array file {} is cut short ({} of {} bytes); refusing to merge",
                name.display(),
                f.file,
                rest.len(),
                f.bytes
            )));
        }
        let (a, tail) = rest.split_at(n);
        rest = tail;
        Ok(Cow::Borrowed(a))
    })?;
    if !rest.is_empty() {
        return Err(ConfigError(format!(
            "shard {}: {} bytes after its last array; refusing to merge",
            name.display(),
            rest.len()
        )));
    }
    Ok(s)
}

/// Refuse `shard` (read from `dir`) when its statistics equal those of a shard read before:
/// a copy under another name, perhaps with an edited replica range.
///
/// # Errors
/// [`ConfigError`] naming both folders.
pub fn refuse_copies(
    before: &[(PathBuf, Shard)],
    dir: &Path,
    shard: &Shard,
) -> Result<(), ConfigError> {
    let d = shard.result_digest();
    match before.iter().find(|(_, s)| s.result_digest() == d) {
        Some((other, _)) => Err(ConfigError(format!(
            "shards {} and {} hold the same statistics (one is a copy of the other): refusing to merge",
            other.display(),
            dir.display()
        ))),
        None => Ok(()),
    }
}

/// `p` made absolute with its symbolic links resolved, also where `p` itself does not exist
/// yet (its parent is resolved).
fn canonical(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    let parent = match p.parent() {
        Some(q) if !q.as_os_str().is_empty() => q.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match (parent.canonicalize(), p.file_name()) {
        (Ok(c), Some(n)) => c.join(n),
        _ => p.to_path_buf(),
    }
}

/// Check the folders of a merge before reading them: at least one shard, none given twice,
/// and an output folder that is not one of them.
///
/// # Errors
/// [`ConfigError`] naming the offending folder.
pub fn check_merge_folders(shards: &[PathBuf], out: &Path) -> Result<(), ConfigError> {
    if shards.is_empty() {
        return Err(ConfigError(
            "merge: no shard folders given: list at least one".into(),
        ));
    }
    let out_c = canonical(out);
    let mut seen: Vec<PathBuf> = Vec::new();
    for s in shards {
        let c = canonical(s);
        if c == out_c {
            return Err(ConfigError(format!(
                "merge --out {} is one of the shards: write the merge into another folder",
                out.display()
            )));
        }
        if seen.contains(&c) {
            return Err(ConfigError(format!(
                "merge: shard {} is given twice",
                s.display()
            )));
        }
        seen.push(c);
    }
    Ok(())
}

/// Read shard folders and merge them in replica order.
///
/// # Errors
/// [`ConfigError`] for unreadable shards ([`read_shard`]), shards of different configs,
/// seeds or step counts, and replica ranges that overlap or leave gaps.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<(Shard, System), ConfigError> {
    let mut shards = Vec::new();
    for d in dirs {
        let s = read_shard(d)?;
        refuse_copies(&shards, d, &s)?;
        shards.push((d.clone(), s));
    }
    merge_shard_set(shards)
}

/// Merge named shards in replica order (what `arsim merge` does once it has read them).
///
/// # Errors
/// As [`merge_shards`], and for an empty list.
pub fn merge_shard_set(mut shards: Vec<(PathBuf, Shard)>) -> Result<(Shard, System), ConfigError> {
    if shards.is_empty() {
        return Err(ConfigError("merge: no shards given".into()));
    }
    shards.sort_by_key(|(_, s)| s.replicas[0]);
    let (d0, first) = &shards[0];
    for (d, s) in &shards[1..] {
        let same = s.config == first.config && s.seed == first.seed && s.steps == first.steps;
        if !same {
            return Err(ConfigError(format!(
                "shards {} and {} differ in config, seed or steps: refusing to merge",
                d0.display(),
                d.display()
            )));
        }
    }
    for w in shards.windows(2) {
        let (a, b) = (&w[0].1.replicas, &w[1].1.replicas);
        if b[0] < a[1] {
            return Err(ConfigError(format!(
                "shards {} and {} have overlapping replica ranges {}..{} and {}..{}",
                w[0].0.display(),
                w[1].0.display(),
                a[0],
                a[1],
                b[0],
                b[1]
            )));
        }
        if b[0] > a[1] {
            return Err(ConfigError(format!(
                "replicas {}..{} are missing between the shards",
                a[1], b[0]
            )));
        }
    }
    let sys = first.config.resolve()?;
    let mut it = shards.into_iter().map(|(_, s)| s);
    let mut merged = it.next().expect("at least one shard");
    // Neither the digests of the first shard nor its statistics describe the merge.
    merged.digest.clear();
    merged.statistics = OnceLock::new();
    for s in it {
        merged.replicas[1] = s.replicas[1];
        merged.result.absorb(s.result);
    }
    Ok((merged, sys))
}

#[cfg(test)]
mod tests;
