//! `hoverplan plan --queries q.csv --shard I/N` (every N-th data row from row I, for job arrays)
//! and `--allow-failures` (exit 0 once the batch ran, whatever each query's outcome).

use std::path::Path;
use std::process::{Command, Output};

fn hoverplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hoverplan")).args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Four quick SIMPLE queries, the third a bad row (not a number).
fn write_queries(dir: &Path) -> String {
    let q = dir.join("q.csv");
    std::fs::write(
        &q,
        "sx,sy,sz,gx,gy,gz,seed\n2,2,1.5,4,2,1.5,1\n2,2,1.5,3,3,1.5,2\n2,2,x,4,2,1.5,1\n3,2,1.5,2,3,1.5,1\n",
    )
    .unwrap();
    q.display().to_string()
}

/// Each JSON line's status and controls.
fn plans(path: &Path) -> Vec<(String, serde_json::Value)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["status"].as_str().unwrap().to_string(), v["controls"].clone())
        })
        .collect()
}

#[test]
fn bad_shards_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let q = write_queries(dir.path());
    let out = dir.path().join("p.jsonl").display().to_string();
    for (shard, why) in [
        ("2/2", "I must be below N"),
        ("0/0", "N must be at least 1"),
        ("1", "is not I/N"),
        ("-1/2", "is not a non-negative integer"),
        ("a/b", "is not a non-negative integer"),
        ("1/2/3", "is not a non-negative integer"),
    ] {
        let flag = format!("--shard={shard}");
        let o = hoverplan(&["plan", "simple", "--queries", &q, "--out", &out, &flag]);
        assert_eq!(o.status.code(), Some(2), "--shard {shard}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "--shard {shard}: {}", stderr(&o));
    }
    assert!(!Path::new(&out).exists(), "no output for bad flags");
}

#[test]
fn shard_and_allow_failures_need_queries() {
    for flags in [&["--shard", "0/2"][..], &["--allow-failures"][..]] {
        let o = hoverplan(&[&["plan", "simple", "--seed", "1"][..], flags].concat());
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("give --queries"), "{}", stderr(&o));
    }
}

/// The shards hold every N-th row from row I, bad rows counted, with the plans of the whole
/// batch; a batch with a failed row exits 1, or 0 with --allow-failures.
#[test]
fn shards_partition_the_batch_and_allow_failures_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let q = write_queries(dir.path());
    let all = dir.path().join("all.jsonl");
    let o = hoverplan(&["plan", "simple", "--queries", &q, "--out", all.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(1), "a bad row fails the batch: {}", stderr(&o));
    let whole = plans(&all);
    assert_eq!(whole.len(), 4);
    assert_eq!(whole[2].0, "invalid");
    for i in 0..2 {
        let part = dir.path().join(format!("s{i}.jsonl"));
        let shard = format!("{i}/2");
        let o = hoverplan(&[
            "plan",
            "simple",
            "--queries",
            &q,
            "--out",
            part.to_str().unwrap(),
            "--shard",
            &shard,
            "--allow-failures",
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0), "--allow-failures: {}", stderr(&o));
        let want: Vec<_> = whole.iter().skip(i).step_by(2).cloned().collect();
        assert_eq!(plans(&part), want, "shard {shard}");
    }
}
