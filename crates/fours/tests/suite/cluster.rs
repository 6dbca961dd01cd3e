//! `fours sweep --slurm N` and `--kubernetes N`: the job files, and the Slurm script run task by
//! task here, with a stand-in `sbatch` that only records what it is asked to submit.

use super::common::{fours, text};
use super::sweep::grid;
use std::path::Path;
use std::process::Command;

/// The sweep's grid without figures.
const GRID: [&str; 8] = {
    let g = super::sweep::GRID;
    [g[0], g[1], g[2], g[3], g[4], g[5], g[6], "--no-plot"]
};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn the_slurm_array_run_task_by_task_merges_into_the_local_table() {
    let dir = tempfile::tempdir().unwrap();
    let (jobs, local) = (dir.path().join("jobs"), dir.path().join("local"));
    let local = grid(&local, "g", &["--no-plot"]);
    let mut args = [&["sweep"][..], &GRID].concat();
    let jobs_dir = jobs.to_str().unwrap();
    args.extend([
        "--name", "g", "--slurm", "3", "--time", "10", "--out", jobs_dir,
    ]);
    let o = fours(&args);
    assert!(o.status.success(), "{}", text(&o));
    let script = jobs.canonicalize().unwrap().join("g.slurm.sh");
    let printed = String::from_utf8_lossy(&o.stdout);
    assert!(
        printed.contains(&format!("submit     sbatch {}", script.display())),
        "{printed}"
    );
    let body = std::fs::read_to_string(&script).unwrap();
    for line in [
        "#SBATCH --array=0-2",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=10",
        &format!(
            "#SBATCH --chdir={}",
            root().canonicalize().unwrap().display()
        ),
    ] {
        assert!(body.lines().any(|l| l == line), "no `{line}` in\n{body}");
    }
    // A stand-in sbatch on the PATH writes its arguments, one a line.
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let submitted = dir.path().join("submitted");
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        format!(
            "#!/bin/sh\nprintf '%s\\n' \"$@\" >> '{}'\n",
            submitted.display()
        ),
    )
    .unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(&sbatch)
        .status()
        .unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    for task in 0..3 {
        let o = Command::new("bash")
            .arg(&script)
            .current_dir(root())
            .env("PATH", &path)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_JOB_ID", "4242")
            .env("SLURM_CPUS_PER_TASK", "2")
            .output()
            .unwrap();
        assert!(o.status.success(), "task {task}: {}", text(&o));
    }
    // Task 0 alone submitted the merge, after the array, ended well.
    let submitted = std::fs::read_to_string(&submitted).unwrap();
    let lines: Vec<&str> = submitted.lines().collect();
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.starts_with("--dependency"))
            .count(),
        1,
        "{submitted}"
    );
    assert!(lines.contains(&"--dependency=afterok:4242"), "{submitted}");
    assert!(lines.contains(&"--job-name=g-merge"), "{submitted}");
    let wrap = lines.iter().position(|l| *l == "--wrap").unwrap();
    let o = Command::new("sh")
        .args(["-c", lines[wrap + 1]])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "the merge: {}", text(&o));
    let merged = jobs.join("g.csv");
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&local).unwrap(),
        "the merged table differs from the local sweep's"
    );
}

#[test]
fn the_kubernetes_jobs_shard_and_merge_the_same_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let mut args = [&["sweep"][..], &GRID].concat();
    args.extend([
        "--jobs",
        "2",
        "--kubernetes",
        "4",
        "--image",
        "lab/fours:1",
        "--out",
        d,
    ]);
    let o = fours(&args);
    assert!(o.status.success(), "{}", text(&o));
    let name = "fig-6.6-4s-sis-gamma-0.5";
    let job = std::fs::read_to_string(dir.path().join(format!("{name}.k8s.yaml"))).unwrap();
    let merge = std::fs::read_to_string(dir.path().join(format!("{name}.merge.k8s.yaml"))).unwrap();
    let items = |yaml: &str| -> Vec<String> {
        yaml.lines()
            .filter_map(|l| l.strip_prefix("            - \""))
            .map(|l| l.trim_end_matches('"').replace("\\\"", "\""))
            .collect()
    };
    let mut want: Vec<String> = vec!["sweep".into()];
    want.extend(GRID[..7].iter().map(|s| s.to_string()));
    want.extend(
        [
            "--name",
            name,
            "--shard",
            "$(SHARD)/4",
            "--jobs",
            "2",
            "--out",
            "/out",
        ]
        .map(String::from),
    );
    assert_eq!(items(&job), want);
    for line in [
        "  name: \"fig-6-6-4s-sis-gamma-0-5\"",
        "  completionMode: Indexed",
        "  completions: 4",
        "          image: \"lab/fours:1\"",
        "            claimName: \"fig-6-6-4s-sis-gamma-0-5-out\"",
        "                  fieldPath: \"metadata.annotations['batch.kubernetes.io/job-completion-index']\"",
    ] {
        assert!(job.lines().any(|l| l == line), "no `{line}` in\n{job}");
    }
    let mut want = vec!["merge".to_string()];
    want.extend((0..4).map(|i| format!("/out/{name}.shard-{i}-of-4.csv")));
    want.extend([
        "--table".into(),
        format!("/out/{name}.csv"),
        "--no-plot".into(),
    ]);
    assert_eq!(items(&merge), want);
    assert!(!merge.contains("completionMode"), "{merge}");
}

#[test]
fn bad_cluster_options_name_the_option_and_the_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    for (extra, says) in [
        (
            vec!["--slurm", "0"],
            "--slurm 0: give 1 to 12 shards for the grid's 12 runs",
        ),
        (
            vec!["--kubernetes", "13"],
            "--kubernetes 13: give 1 to 12 shards",
        ),
        (
            vec!["--slurm", "2", "--time", "2h"],
            "--time 2h: minutes, MM:SS",
        ),
        (
            vec!["--slurm", "2", "--partition", "a b"],
            "--partition a b: a partition's name",
        ),
        (
            vec!["--slurm", "2", "--shard", "0/2"],
            "cannot be used with",
        ),
        (vec!["--partition", "batch"], "--slurm <N>"),
    ] {
        let mut args = [&["sweep"][..], &GRID].concat();
        args.extend(["--out", d]);
        args.extend(extra.iter().copied());
        let o = fours(&args);
        assert!(!o.status.success(), "{extra:?} ran");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{extra:?}: {e}");
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "a file was written"
    );
}
