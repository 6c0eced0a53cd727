//! `shard.json`: everything needed to merge a run with others over other replica slices,
//! sealed with a digest, and the merge that checks and combines shards.

use crate::config::{Config, ConfigError, System};
use crate::run::RunResult;
use crate::run_dir::fnv1a;
use ar_driver::Plan;
use std::path::{Path, PathBuf};

/// Format of `shard.json`: 1 adds the digest and this field.
pub const SHARD_FORMAT: u32 = 1;

/// Everything needed to merge a run with others: written as `shard.json` by every run.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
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
    /// Layout of this file ([`SHARD_FORMAT`]; absent, read as 0, before it).
    #[serde(default)]
    pub format: u32,
    /// Digest of the other fields (`Shard::seal`), checked by `merge`.
    #[serde(default)]
    pub digest: String,
}

/// The mergeable record of a run (`shard.json`).
pub fn shard(cfg: &Config, opt: &Plan, res: &RunResult) -> Shard {
    Shard {
        version: env!("CARGO_PKG_VERSION").into(),
        config: cfg.clone(),
        seed: opt.seed,
        replicas: [opt.replicas.start, opt.replicas.end],
        steps: opt.steps,
        result: res.clone(),
        format: 0,
        digest: String::new(),
    }
    .seal()
}

impl Shard {
    /// The digest of the shard's contents (the shard with an empty digest).
    fn content_digest(&self) -> String {
        let mut s = self.clone();
        s.digest = String::new();
        fnv1a(
            serde_json::to_string(&s)
                .expect("a shard serializes")
                .as_bytes(),
        )
    }

    /// Set the format and the digest: call last, before writing.
    pub fn seal(mut self) -> Self {
        self.format = SHARD_FORMAT;
        self.digest = self.content_digest();
        self
    }

    /// Check a shard read from `path`: this arsim's version and format, its digest, and
    /// a replica range that matches the replicas its statistics hold.
    ///
    /// # Errors
    /// [`ConfigError`] naming the file and what does not match.
    pub fn verify(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |why: String| {
            ConfigError(format!(
                "shard {}: {why}; refusing to merge",
                path.display()
            ))
        };
        let version = env!("CARGO_PKG_VERSION");
        if self.format != SHARD_FORMAT || self.version != version {
            return Err(bad(format!(
                "written by arsim {} in shard format {}, this arsim {version} merges format {SHARD_FORMAT}",
                self.version, self.format
            )));
        }
        if self.digest != self.content_digest() {
            return Err(bad(
                "its contents do not match its digest (the file was edited)".into(),
            ));
        }
        let [a, b] = self.replicas;
        let held = self.result.balances.len() as u64;
        if a >= b || b - a != held {
            return Err(bad(format!(
                "replicas {a}..{b} but its statistics hold {held} replicas"
            )));
        }
        Ok(())
    }

    /// [`fnv1a`] of the statistics alone: equal for a copy of a shard under another name or
    /// replica range.
    pub fn result_digest(&self) -> String {
        fnv1a(
            serde_json::to_string(&self.result)
                .expect("statistics serialize")
                .as_bytes(),
        )
    }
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
/// [`ConfigError`] for unreadable shards, shards of different configs, seeds or step counts,
/// and replica ranges that overlap or leave gaps.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<(Shard, System), ConfigError> {
    let mut shards = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p)
            .map_err(|e| ConfigError(format!("cannot read shard {}: {e}", p.display())))?;
        let s = parse_shard(&p, &text)?;
        refuse_copies(&shards, d, &s)?;
        shards.push((d.clone(), s));
    }
    merge_shard_set(shards)
}

/// Parse and check the text of a `shard.json` (`name` says where it came from in the
/// error): its version, format and digest ([`Shard::verify`]).
///
/// # Errors
/// [`ConfigError`] if it is not a shard file or fails its checks.
pub fn parse_shard(name: &Path, text: &str) -> Result<Shard, ConfigError> {
    let s: Shard = serde_json::from_str(text)
        .map_err(|e| ConfigError(format!("shard {} is not a shard file: {e}", name.display())))?;
    s.verify(name)?;
    Ok(s)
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
    for s in it {
        merged.replicas[1] = s.replicas[1];
        merged.result.absorb(s.result);
    }
    Ok((merged, sys))
}
