//! The config front end under generated input: 10^5 texts made from a valid config by
//! deleting, duplicating and replacing lines, replacing values by values of other kinds, and
//! flipping characters. Parsing, resolving and planning never panic, and every refusal is
//! one line that names what it refuses.

use ar_cli::config;
use ar_cli::plan::{run_plan, RunOverrides};
use proptest::prelude::*;

mod common;

/// [`common::BASE`] with two lags, so the mutations reach `[measure]` too.
fn base() -> String {
    format!("{}[measure]\nlags = [1, 2]\n", common::BASE.trim_start())
}

/// Values of every kind a user might write where another was expected.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "3",
    "20.0",
    "1e300",
    "-1e-300",
    "nan",
    "inf",
    "1e9",
    "18446744073709551616",
    "\"x\"",
    "\"trains\"",
    "\"reflux\"",
    "\"periodic\"",
    "true",
    "[]",
    "[1, 2, 3, 4]",
    "[0]",
    "{}",
    "\"\"",
    "2024-01-01",
];

fn mutate(lines: &[&str], ops: &[(u8, usize, usize)]) -> String {
    let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    for &(op, i, j) in ops {
        if v.is_empty() {
            break;
        }
        let i = i % v.len();
        match op % 5 {
            0 => {
                v.remove(i);
            }
            1 => {
                let l = v[i].clone();
                v.insert(i, l);
            }
            2 => {
                if let Some((k, _)) = v[i].split_once('=') {
                    v[i] = format!("{k}= {}", VALUES[j % VALUES.len()]);
                }
            }
            3 => {
                let l = v[j % v.len()].clone();
                v[i] = l;
            }
            _ => {
                let mut b = v[i].clone().into_bytes();
                if !b.is_empty() {
                    let k = j % b.len();
                    let pick = b"=[]\"#.x0 \t";
                    b[k] = pick[j % pick.len()];
                }
                v[i] = String::from_utf8_lossy(&b).into_owned();
            }
        }
    }
    v.join("\n")
}

fn one_line(e: &str) {
    assert!(!e.trim().is_empty(), "empty message");
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100_000, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn generated_configs_never_panic_and_refuse_in_one_line(
        ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..4)
    ) {
        let base = base();
        let lines: Vec<&str> = base.lines().collect();
        let text = mutate(&lines, &ops);
        match config::parse(&text) {
            Err(e) => one_line(&e.to_string()),
            Ok(cfg) => match cfg.resolve() {
                Err(e) => one_line(&e.to_string()),
                Ok(sys) => {
                    if let Err(e) = run_plan(&cfg, &sys, &RunOverrides::default()) {
                        one_line(&e.to_string());
                    }
                }
            },
        }
    }
}
