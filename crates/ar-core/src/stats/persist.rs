//! How [`CovarianceStats`] is saved: the block buffer cut to its rows, the batches stacked
//! into arrays.

use super::*;

/// The serialized form of [`CovarianceStats`]: the block buffer cut to its `rows` rows.
#[derive(Serialize)]
struct CovarianceView<'a> {
    dim: usize,
    batch_len: u64,
    batches: &'a [Moments],
    current: &'a Moments,
    block: &'a [f64],
    rows: usize,
}

/// The serialized form inside [`npy::split`]: the moments of the batches stacked into two
/// arrays beside the document, `NAME-means` (`K x dim`) and `NAME-m2` (`K x dim x dim`),
/// and the buffered rows as a third (`NAME-block`, `rows x dim`) when there are any.
#[derive(Serialize)]
struct StackedView<'a> {
    dim: usize,
    batch_len: u64,
    stacked: Stacked,
    block: Slot<'a>,
    rows: usize,
}

/// Numbers written inline, or the name of the array beside the document that holds them.
#[derive(Serialize)]
#[serde(untagged)]
enum Slot<'a> {
    Inline(&'a [f64]),
    Named(String),
}

/// Where the stacked moments are: the sample count of each of the `K` stacked batches (the
/// completed batches, then the batch being filled if `filling`) and the names of the arrays.
#[derive(Serialize, Deserialize)]
struct Stacked {
    counts: Vec<u64>,
    filling: bool,
    means: String,
    m2: String,
}

/// What [`CovarianceStats`] is restored from (see [`CovarianceView`] and [`StackedView`]).
#[derive(Deserialize)]
pub(super) struct CovarianceState {
    dim: usize,
    batch_len: u64,
    #[serde(default)]
    batches: Option<Vec<Moments>>,
    #[serde(default)]
    current: Option<Moments>,
    #[serde(default)]
    stacked: Option<Stacked>,
    #[serde(deserialize_with = "npy::vec_f64::deserialize")]
    block: Vec<f64>,
    rows: usize,
}

impl Serialize for CovarianceStats {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let current = self.settled();
        let block = &self.block[..self.rows * self.dim];
        let Some(name) = npy::group("stats") else {
            return CovarianceView {
                dim: self.dim,
                batch_len: self.batch_len,
                batches: &self.batches,
                current: &current,
                block,
                rows: self.rows,
            }
            .serialize(s);
        };
        let filling = current.n > 0;
        let stack: Vec<&Moments> = self
            .batches
            .iter()
            .chain(filling.then_some(&*current))
            .collect();
        let (k, d) = (stack.len(), self.dim);
        let means: Vec<f64> = stack.iter().flat_map(|m| m.mean.iter().copied()).collect();
        let m2: Vec<f64> = stack.iter().flat_map(|m| m.m2.iter().copied()).collect();
        let stacked = Stacked {
            counts: stack.iter().map(|m| m.n).collect(),
            filling,
            means: format!("{name}-means"),
            m2: format!("{name}-m2"),
        };
        npy::put(stacked.means.clone(), npy::Array::f64(vec![k, d], means));
        npy::put(stacked.m2.clone(), npy::Array::f64(vec![k, d, d], m2));
        let block = match self.rows {
            0 => Slot::Inline(block),
            rows => {
                let b = format!("{name}-block");
                npy::put(b.clone(), npy::Array::f64(vec![rows, d], block.to_vec()));
                Slot::Named(b)
            }
        };
        StackedView {
            dim: self.dim,
            batch_len: self.batch_len,
            stacked,
            block,
            rows: self.rows,
        }
        .serialize(s)
    }
}

/// The batches and the batch being filled of stacked moments (see [`StackedView`]).
fn unstack(st: Stacked, d: usize) -> Result<(Vec<Moments>, Moments), String> {
    let k = st.counts.len();
    let err = |e: serde::de::value::Error| e.to_string();
    let means = npy::take_f64(&st.means, &[k, d]).map_err(err)?;
    let m2 = npy::take_f64(&st.m2, &[k, d, d]).map_err(err)?;
    let mut all: Vec<Moments> = st
        .counts
        .iter()
        .zip(means.chunks_exact(d.max(1)))
        .zip(m2.chunks_exact((d * d).max(1)))
        .map(|((&n, mean), m2)| Moments {
            n,
            mean: mean[..d].to_vec(),
            m2: m2[..d * d].to_vec(),
        })
        .collect();
    all.resize(k, Moments::new(d));
    let current = match st.filling {
        true => all.pop().ok_or("a batch being filled among no batches")?,
        false => Moments::new(d),
    };
    Ok((all, current))
}

impl TryFrom<CovarianceState> for CovarianceStats {
    type Error = String;

    fn try_from(c: CovarianceState) -> Result<Self, String> {
        let d = c.dim;
        let (batches, current) = match (c.stacked, c.batches, c.current) {
            (Some(st), None, None) => unstack(st, d)?,
            (None, Some(b), Some(cur)) => (b, cur),
            _ => return Err("statistics need either batches and current or stacked".into()),
        };
        if c.batch_len == 0 || c.rows >= BLOCK || c.block.len() != c.rows * d {
            return Err(format!(
                "inconsistent statistics: batch_len = {}, {} buffered rows, {} buffered values for dim {d}",
                c.batch_len,
                c.rows,
                c.block.len()
            ));
        }
        if let Some(m) = batches
            .iter()
            .chain([&current])
            .find(|m| m.mean.len() != d || m.m2.len() != d * d)
        {
            return Err(format!(
                "moments of dimension {} in statistics of dimension {d}",
                m.mean.len()
            ));
        }
        // `push` allocates the buffer on the first sample; rows past `rows` are scratch.
        let mut block = c.block;
        if c.rows > 0 {
            block.resize(BLOCK * d, 0.0);
        }
        Ok(Self {
            dim: d,
            batch_len: c.batch_len,
            batches,
            current,
            block,
            rows: c.rows,
            stale: false,
            work: Work::default(),
        })
    }
}
