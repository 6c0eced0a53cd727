use super::*;

fn layout(s: &str) -> Vec<String> {
    s.chars()
        .map(|c| if c == 'p' { "particle" } else { "continuum" }.to_string())
        .collect()
}

#[test]
fn rows_follow_the_interfaces() {
    assert_eq!(layout_rows(&layout(&"p".repeat(10))), vec![5]);
    let article = "p".repeat(10) + &"c".repeat(10);
    assert_eq!(layout_rows(&layout(&article)), vec![5, 10, 11]);
    let block = "c".repeat(7) + &"p".repeat(5) + &"c".repeat(8);
    assert_eq!(layout_rows(&layout(&block)), vec![7, 8, 10, 12, 13]);
    let continuum_left = "c".repeat(4) + &"p".repeat(4);
    assert_eq!(layout_rows(&layout(&continuum_left)), vec![4, 5, 6]);
    assert_eq!(layout_rows(&layout(&"c".repeat(20))), vec![10]);
    assert_eq!(layout_rows(&layout("pc")), vec![1, 2]);
    assert!(layout_rows(&[]).is_empty());
}

#[test]
fn the_title_names_config_seed_and_steps() {
    let s = serde_json::json!({
        "command": "run", "config_file": "hybrid.toml", "seed": 7,
        "replicas": [0, 2], "steps": 4000, "samples": 800,
    });
    assert_eq!(
        run_title(&s).unwrap(),
        "hybrid.toml: seed 7, 2 replicas x 4000 steps, 800 samples"
    );
    let shard = serde_json::json!({ "seed": 7, "replicas": [2, 3], "steps": 10 });
    assert_eq!(run_title(&shard).unwrap(), "seed 7, replica 2 x 10 steps");
    let th = serde_json::json!({ "command": "theory", "config_file": "a.toml" });
    assert_eq!(run_title(&th).unwrap(), "a.toml: exact theory");
}
