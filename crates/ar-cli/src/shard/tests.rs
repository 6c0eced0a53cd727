use super::*;
use ar_core::stats::CovarianceStats;

fn sample() -> Shard {
    let cfg = crate::config::parse(
        "[grid]\ncells = 3\n[physics]\nmodel = \"diffusion\"\n[method]\nparticle = \"none\"\ncontinuum = \"stochastic\"\n[time]\ndt_fraction = 0.1\nsteps = 40\n",
    )
    .unwrap();
    let mut density = CovarianceStats::new(3, 4);
    for t in 0..20 {
        density.push(&[t as f64, (t * t) as f64 / 7.0, -0.0]);
    }
    density.finish();
    let res = RunResult {
        density,
        velocity: None,
        lagged: None,
        balances: vec![Default::default()],
        negative_events: 3,
        invalid_samples: 0,
        spectrum: None,
        wall_seconds: 0.1,
    };
    shard(&cfg, &Plan::default().with_replicas(0..1), &res)
}

fn refused(bytes: &[u8], needle: &str) {
    let e = parse_shard_bytes(Path::new("#0"), bytes).unwrap_err().0;
    assert!(e.contains(needle), "{e}");
    assert!(!e.contains('\n'), "one line: {e}");
}

#[test]
fn a_blob_is_shard_json_and_its_arrays_and_reads_back_exactly() {
    let sh = sample();
    let blob = sh.to_bytes();
    let files = sh.files();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "shard-stats0-means.npy",
            "shard-stats0-m2.npy",
            "shard.json"
        ]
    );
    let mut joined = files[2].1.clone();
    joined.extend(files[..2].iter().flat_map(|(_, b)| b.iter().copied()));
    assert_eq!(blob, joined);
    let back = parse_shard_bytes(Path::new("#0"), &blob).unwrap();
    let json = |r: &RunResult| serde_json::to_string(r).unwrap();
    assert_eq!(json(&back.result), json(&sh.result));
    assert_eq!(back.result_digest(), sh.result_digest());
    // A newline between shard.json and the arrays is allowed.
    let (h, a) = blob.split_at(files[2].1.len());
    let spaced = [h, b"\n", a].concat();
    assert!(parse_shard_bytes(Path::new("#0"), &spaced).is_ok());
}

#[test]
fn damaged_blobs_are_refused_in_one_line() {
    let blob = sample().to_bytes();
    refused(&blob[..blob.len() - 1], "is cut short");
    refused(&[&blob[..], b"x"].concat(), "bytes after its last array");
    let mut flipped = blob.clone();
    let n = flipped.len();
    flipped[n - 5] ^= 0x10;
    refused(&flipped, "array file shard-stats0-m2.npy");
    let text = String::from_utf8_lossy(&blob).into_owned();
    let edited = text.replacen("\"negative_events\":3", "\"negative_events\":4", 1);
    assert_ne!(edited, text);
    refused(edited.as_bytes(), "was edited");
    refused(b"{}", "shard format 0");
    refused(b"not json", "is not a shard file");
}

#[test]
fn an_array_of_another_shape_is_refused_even_with_matching_digests() {
    let sh = sample();
    let mut e = sh.encode();
    // Re-declare the second moments as 4 x 9 (same bytes, same digest, other shape).
    e.head.arrays[1].shape = vec![4, 9];
    e.head.digest = e.head.content_digest();
    let mut blob = serde_json::to_vec(&e.head).unwrap();
    e.arrays.iter().for_each(|(_, b)| blob.extend_from_slice(b));
    refused(
        &blob,
        "<f8 of shape [5, 3, 3], listed as <f8 of shape [4, 9]",
    );
}
