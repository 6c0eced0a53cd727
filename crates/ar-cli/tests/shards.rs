//! Shards: merged shards equal one run, and bad shard sets are refused.

mod common;
use common::{refused_args as refused, run_ok, same_results, write_config, BASE};

#[test]
fn merged_shards_equal_one_run_and_bad_shard_sets_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "ok.toml", BASE);
    let c = cfg.to_str().unwrap();
    let d = |n: &str| tmp.path().join(n);
    run_ok(&[
        "run",
        c,
        "--out",
        d("all").to_str().unwrap(),
        "--replicas",
        "0..3",
    ]);
    run_ok(&[
        "run",
        c,
        "--out",
        d("s0").to_str().unwrap(),
        "--replicas",
        "0..1",
    ]);
    run_ok(&[
        "run",
        c,
        "--out",
        d("s1").to_str().unwrap(),
        "--replicas",
        "1..3",
    ]);
    run_ok(&[
        "merge",
        d("s1").to_str().unwrap(),
        d("s0").to_str().unwrap(),
        "--out",
        d("merged").to_str().unwrap(),
    ]);
    same_results(&d("all"), &d("merged"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d("merged").join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["replicas"], serde_json::json!([0, 3]));

    // Overlap.
    refused(
        &[
            "merge",
            d("all").to_str().unwrap(),
            d("s1").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "overlapping",
    );
    // A gap.
    run_ok(&[
        "run",
        c,
        "--out",
        d("s3").to_str().unwrap(),
        "--replicas",
        "3..4",
    ]);
    refused(
        &[
            "merge",
            d("s0").to_str().unwrap(),
            d("s3").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "missing",
    );
    // A different config.
    let other = write_config(
        tmp.path(),
        "other.toml",
        &BASE.replace("seed = 5", "seed = 6"),
    );
    run_ok(&[
        "run",
        other.to_str().unwrap(),
        "--out",
        d("o1").to_str().unwrap(),
        "--replicas",
        "1..3",
    ]);
    refused(
        &[
            "merge",
            d("s0").to_str().unwrap(),
            d("o1").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "differ",
    );
    refused(
        &[
            "merge",
            d("nothing").to_str().unwrap(),
            "--out",
            d("x").to_str().unwrap(),
        ],
        "shard",
    );
    assert!(!d("x").exists(), "no output from a refused merge");
}
