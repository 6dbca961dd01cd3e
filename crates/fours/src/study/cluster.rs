//! A sweep's job scripts for a cluster: a Slurm job array and a Kubernetes indexed Job, each
//! running one `--shard i/N` per task into a shared folder, and the `fours merge` after them.

use std::fmt::Write as _;
use std::path::PathBuf;

/// The largest array Slurm takes by default (`MaxArraySize = 1001`: indices 0…1000).
pub const MAX_SLURM_TASKS: u64 = 1001;

/// One sharded sweep, as every task of a cluster job runs it.
#[derive(Clone, Debug)]
pub struct ClusterJob {
    /// The table's name: job names and file names derive from it.
    pub name: String,
    /// How many shards (tasks).
    pub shards: u64,
    /// The `fours sweep` arguments every task shares (scenes and grid, no --shard/--jobs/--out).
    pub args: Vec<String>,
    /// Threads per task.
    pub cpus: usize,
    /// Options of the merge after the array (`--parquet`, `--no-plot`).
    pub merge_options: Vec<String>,
}

/// A Slurm job array and the merge it submits.
#[derive(Clone, Debug)]
pub struct Slurm {
    /// The `fours` program the tasks run (overridable by `$FOURS` at submission).
    pub program: PathBuf,
    /// The folder the tasks run in (the scenes' relative paths are relative to it).
    pub chdir: PathBuf,
    /// The shards' and the merged table's folder, on a file system every node sees.
    pub out: PathBuf,
    pub partition: Option<String>,
    /// Slurm's time limit per task, e.g. `30`, `2:00:00` or `1-12`.
    pub time: Option<String>,
}

/// A Kubernetes indexed Job and the merge Job to apply after it.
#[derive(Clone, Debug)]
pub struct Kubernetes {
    /// The container image holding `fours` and the scene files.
    pub image: String,
    /// The folder in the image the scenes' relative paths are relative to.
    pub workdir: String,
    /// The PersistentVolumeClaim, mounted at [`K8S_OUT`], that holds the shards.
    pub claim: String,
}

/// Where the Kubernetes Jobs mount their claim.
pub const K8S_OUT: &str = "/out";

impl ClusterJob {
    /// `fours merge`'s arguments, every shard named (no shell to expand a pattern).
    fn merge_args(&self, out: &str) -> Vec<String> {
        let mut a = vec!["merge".to_string()];
        a.extend(
            (0..self.shards)
                .map(|i| format!("{out}/{}.shard-{i}-of-{}.csv", self.name, self.shards)),
        );
        a.extend(["--table".into(), format!("{out}/{}.csv", self.name)]);
        a.extend(self.merge_options.iter().cloned());
        a
    }

    /// A bash script for `sbatch`: the array of shards; its task 0 submits the merge, to run
    /// once every task has ended well (`afterok`).
    pub fn slurm_script(&self, s: &Slurm) -> String {
        let out = s.out.display().to_string();
        let name = &self.name;
        let mut t = String::new();
        let _ = writeln!(t, "#!/bin/bash");
        let _ = writeln!(
            t,
            "# The sweep {name} in {} shards, written by fours {}. Submit it with",
            self.shards,
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(t, "#   sbatch {}", quote(&format!("{out}/{name}.slurm.sh")));
        let _ = writeln!(t, "#SBATCH --job-name={name}");
        let _ = writeln!(t, "#SBATCH --array=0-{}", self.shards - 1);
        let _ = writeln!(t, "#SBATCH --cpus-per-task={}", self.cpus);
        let _ = writeln!(t, "#SBATCH --chdir={}", s.chdir.display());
        let _ = writeln!(t, "#SBATCH --output={out}/{name}.slurm-%A_%a.out");
        if let Some(p) = &s.partition {
            let _ = writeln!(t, "#SBATCH --partition={p}");
        }
        if let Some(time) = &s.time {
            let _ = writeln!(t, "#SBATCH --time={time}");
        }
        let _ = writeln!(t, "set -euo pipefail");
        let _ = writeln!(
            t,
            "FOURS=\"${{FOURS:-{}}}\"",
            escape_dq(&s.program.display().to_string())
        );
        let _ = writeln!(
            t,
            "# Task 0 submits the merge (once: not again when requeued)."
        );
        let _ = writeln!(
            t,
            "if [ \"$SLURM_ARRAY_TASK_ID\" = 0 ] && [ \"${{SLURM_RESTART_COUNT:-0}}\" = 0 ]; then"
        );
        // The shell of the merge job finds the shards; `fours merge` checks they are all there.
        let mut merge = format!(
            "merge {o}/{n}.shard-*-of-{}.csv --table {o}/{n}.csv",
            self.shards,
            o = quote(&out),
            n = quote(name)
        );
        for a in &self.merge_options {
            merge.push(' ');
            merge.push_str(&quote(a));
        }
        let mut submit = vec![
            "sbatch".to_string(),
            "--dependency=afterok:\"$SLURM_ARRAY_JOB_ID\"".into(),
            "--kill-on-invalid-dep=yes".into(),
            format!("--job-name={name}-merge"),
            format!("--output={}", quote(&format!("{out}/{name}.merge-%j.out"))),
        ];
        if let Some(p) = &s.partition {
            submit.push(format!("--partition={p}"));
        }
        // Double-quoted for the submitting shell, which puts in $FOURS.
        submit.push(format!(
            "--wrap \"exec \\\"$FOURS\\\" {}\"",
            escape_dq(&merge)
        ));
        let _ = writeln!(t, "  {}", submit.join(" \\\n    "));
        let _ = writeln!(t, "fi");
        let mut task = vec!["exec \"$FOURS\" sweep".to_string()];
        for a in self.args.iter().map(|a| quote(a)) {
            // An option and its value on one line.
            match task.last_mut() {
                Some(l) if l.starts_with("--") && !l.contains(' ') && !a.starts_with("--") => {
                    l.push(' ');
                    l.push_str(&a);
                }
                _ => task.push(a),
            }
        }
        task.push(format!(
            "--shard \"$SLURM_ARRAY_TASK_ID/{}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --out {}",
            self.shards,
            quote(&out)
        ));
        let _ = writeln!(t, "{}", task.join(" \\\n  "));
        t
    }

    /// Two YAML documents' worth: the indexed Job of the shards (`<name>.k8s.yaml`) and the
    /// merge Job (`<name>.merge.k8s.yaml`), both `batch/v1`.
    pub fn kubernetes_jobs(&self, k: &Kubernetes) -> (String, String) {
        let mut args = vec!["sweep".to_string()];
        args.extend(self.args.iter().cloned());
        args.extend([
            "--shard".into(),
            format!("$(SHARD)/{}", self.shards),
            "--jobs".into(),
            self.cpus.to_string(),
            "--out".into(),
            K8S_OUT.into(),
        ]);
        let sweep = self.k8s_job(k, &self.name, &args, true);
        let merge = self.k8s_job(
            k,
            &format!("{}-merge", self.name),
            &self.merge_args(K8S_OUT),
            false,
        );
        (sweep, merge)
    }

    fn k8s_job(&self, k: &Kubernetes, name: &str, args: &[String], indexed: bool) -> String {
        let q = |s: &str| serde_json::to_string(s).expect("a string serialises");
        let mut t = String::new();
        let _ = writeln!(t, "# Written by fours {}.", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(t, "apiVersion: batch/v1");
        let _ = writeln!(t, "kind: Job");
        let _ = writeln!(t, "metadata:");
        let _ = writeln!(t, "  name: {}", q(&k8s_name(name)));
        let _ = writeln!(t, "  labels:");
        let _ = writeln!(t, "    app.kubernetes.io/name: fours");
        let _ = writeln!(t, "spec:");
        if indexed {
            let _ = writeln!(t, "  completionMode: Indexed");
            let _ = writeln!(t, "  completions: {}", self.shards);
            let _ = writeln!(t, "  parallelism: {}", self.shards);
        }
        let _ = writeln!(
            t,
            "  backoffLimit: {}",
            if indexed { self.shards } else { 1 }
        );
        let _ = writeln!(t, "  template:");
        let _ = writeln!(t, "    spec:");
        let _ = writeln!(t, "      restartPolicy: Never");
        let _ = writeln!(t, "      containers:");
        let _ = writeln!(t, "        - name: fours");
        let _ = writeln!(t, "          image: {}", q(&k.image));
        let _ = writeln!(t, "          workingDir: {}", q(&k.workdir));
        let _ = writeln!(t, "          command: [\"fours\"]");
        let _ = writeln!(t, "          args:");
        for a in args {
            let _ = writeln!(t, "            - {}", q(a));
        }
        if indexed {
            // The controller's annotation, as a variable the args can expand.
            let _ = writeln!(t, "          env:");
            let _ = writeln!(t, "            - name: SHARD");
            let _ = writeln!(t, "              valueFrom:");
            let _ = writeln!(t, "                fieldRef:");
            let _ = writeln!(
                t,
                "                  fieldPath: \"metadata.annotations['batch.kubernetes.io/job-completion-index']\""
            );
        }
        let cpus = if indexed { self.cpus } else { 1 };
        let _ = writeln!(t, "          resources:");
        let _ = writeln!(t, "            requests:");
        let _ = writeln!(t, "              cpu: \"{cpus}\"");
        let _ = writeln!(t, "          volumeMounts:");
        let _ = writeln!(t, "            - name: out");
        let _ = writeln!(t, "              mountPath: {}", q(K8S_OUT));
        let _ = writeln!(t, "      volumes:");
        let _ = writeln!(t, "        - name: out");
        let _ = writeln!(t, "          persistentVolumeClaim:");
        let _ = writeln!(t, "            claimName: {}", q(&k.claim));
        t
    }
}

/// A Kubernetes object name (RFC 1123 label: lower case, digits and '-', at most 63).
pub fn k8s_name(name: &str) -> String {
    let mut n: String = name
        .chars()
        .map(|c| match c.to_ascii_lowercase() {
            c @ ('a'..='z' | '0'..='9') => c,
            _ => '-',
        })
        .collect();
    n.truncate(63);
    let n = n.trim_matches('-');
    if n.is_empty() {
        "fours".into()
    } else {
        n.into()
    }
}

/// A word for bash, single-quoted when it needs it.
pub fn quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+%@".contains(c));
    if plain {
        s.into()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// `s` for the inside of a bash double-quoted word.
fn escape_dq(s: &str) -> String {
    s.chars()
        .flat_map(|c| match c {
            '"' | '$' | '`' | '\\' => vec!['\\', c],
            c => vec![c],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_for_bash() {
        assert_eq!(quote("scenes/a.toml"), "scenes/a.toml");
        assert_eq!(quote("rig.air_gap=0.4e-3"), "rig.air_gap=0.4e-3");
        assert_eq!(quote("gap 0.4: rig.x=1"), "'gap 0.4: rig.x=1'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote(""), "''");
        assert_eq!(
            escape_dq("merge 'a b' $x \"y\""),
            r#"merge 'a b' \$x \"y\""#
        );
        assert_eq!(k8s_name("Fig-4.20_map"), "fig-4-20-map");
    }
}
