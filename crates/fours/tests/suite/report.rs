//! `fours report`: a study file into one self-contained HTML page and its Markdown twin.

use super::common::{fours, text};
use std::path::Path;

/// A small study on the exact engine: two cases, two variants, a range and tolerances.
fn study(dir: &Path) -> std::path::PathBuf {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let path = dir.join("small.toml");
    std::fs::write(
        &path,
        format!(
            r#"description = "A small study of the 4S's second spring"
question = "What do a stiffer or a softer second spring do to the payload & the harvest <in Table 2.3>?"

[study]
cases = ["{root}/scenes/thesis/table-2.3-closed-loop.toml", "{root}/scenes/thesis/table-5.1-surface-law.toml"]
metrics = ["x1_rms", "stored_energy"]
set = ["run.t_end=20"]

[[study.variants]]
name = "stiff"
set = ["plant.k2=2"]

[[study.variants]]
name = "soft"
set = ["plant.k2=0.5"]

[[study.sweeps]]
title = "Forcing frequency"
scene = "{root}/scenes/thesis/table-2.3-closed-loop.toml"
vary = ["disturbance.eta_d=2:12:4"]

[study.tolerances]
scene = "{root}/scenes/thesis/table-2.3-closed-loop.toml"
samples = 12
dists = ["disturbance.amplitude=normal:1:0.1"]
"#
        ),
    )
    .unwrap();
    path
}

/// The tags of an HTML page balance (void elements aside), and it has one html, head and
/// body: a check of the page as written, not of HTML at large (`.ci/run` parses the shipped
/// studies' reports with html5lib, strictly).
fn assert_balanced(html: &str) {
    const VOID: [&str; 5] = ["meta", "img", "br", "hr", "link"];
    let mut open: Vec<String> = vec![];
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest.find('>').expect("a tag ends");
        let tag = &rest[..end];
        rest = &rest[end + 1..];
        if tag.starts_with('!') {
            continue;
        }
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect();
        if VOID.contains(&name.as_str()) {
            continue;
        }
        if tag.starts_with('/') {
            assert_eq!(
                open.pop().as_deref(),
                Some(name.as_str()),
                "</{name}> closes"
            );
        } else {
            open.push(name);
        }
    }
    assert!(open.is_empty(), "unclosed: {open:?}");
    for t in ["<html", "<head>", "<body>", "</html>"] {
        assert_eq!(html.matches(t).count(), 1, "{t}");
    }
}

#[test]
fn a_study_makes_one_self_contained_report() {
    let dir = tempfile::tempdir().unwrap();
    let file = study(dir.path());
    let out = dir.path().join("report");
    let o = fours(&[
        "report",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let said = text(&o);
    assert!(o.status.success(), "{said}");
    // Said up front: 2 cases × 3 + 4 × 3 + 12 × 3 runs.
    assert!(said.starts_with("estimate   54 runs, about"), "{said}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_balanced(&html);
    // The question, escaped; the headline table with every variant; the commands.
    assert!(html.contains("payload &amp; the harvest &lt;in Table 2.3&gt;?"));
    for v in ["baseline", "stiff", "soft"] {
        assert!(html.contains(&format!("<td>{v}</td>")), "{v}");
    }
    assert!(md.contains("| table-2.3-closed-loop | stiff |"), "{md}");
    assert!(
        md.matches("fours sweep ").count() == 3,
        "a command per part: {md}"
    );
    assert!(md.contains("--samples 12 --seed 1 --dist disturbance.amplitude=normal:1:0.1"));
    // Every figure the Markdown names is beside it and embedded in the page.
    let figures: Vec<&str> = md
        .lines()
        .filter_map(|l| l.strip_prefix("![").and_then(|l| l.split_once("](")))
        .map(|(_, f)| f.trim_end_matches(')'))
        .collect();
    assert!(figures.len() >= 4, "{figures:?}");
    assert!(
        figures.contains(&"tolerances-x1_rms-histogram.png"),
        "{figures:?}"
    );
    use base64::Engine as _;
    for f in &figures {
        let png = std::fs::read(out.join(f)).unwrap();
        let data = base64::engine::general_purpose::STANDARD.encode(&png);
        assert!(html.contains(&data), "{f} embedded");
    }
    assert_eq!(
        html.matches("data:image/png;base64,").count(),
        figures.len()
    );
    for t in [
        "cases.csv",
        "range-1.csv",
        "tolerances.csv",
        "tolerances.stats.csv",
    ] {
        assert!(out.join(t).exists(), "{t}");
    }
    // Each case's runs are recordings of their own: the case as the application (its dots
    // as dashes), the variant in the file name.
    for case in ["table-2.3-closed-loop", "table-5.1-surface-law"] {
        for v in ["baseline", "stiff", "soft"] {
            let rrd = out.join("recordings").join(format!("{case}-{v}.rrd"));
            assert!(
                fours_record::read::rrd_is_finished(&rrd).unwrap(),
                "{rrd:?}"
            );
            assert_eq!(
                fours_record::read::rrd_application(&rrd).unwrap(),
                case.replace('.', "-")
            );
            assert!(out
                .join("recordings")
                .join(format!("{case}-{v}.mcap"))
                .exists());
        }
    }
    assert!(
        md.contains("`rerun recordings/*.rrd` opens them side by side"),
        "{md}"
    );
}

#[test]
fn a_bad_study_is_named_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = study(dir.path());
    let text_of = std::fs::read_to_string(&file).unwrap();
    for (from, to, says) in [
        ("name = \"soft\"", "name = \"baseline\"", "study.variants"),
        (
            "disturbance.eta_d=2:12:4",
            "disturbance.eta_d=12:2:4",
            "study.sweeps.vary",
        ),
        ("normal:1:0.1", "normal:1:-0.1", "study.tolerances.dists"),
        ("plant.k2=0.5", "plant.nope=0.5", "--variant soft"),
    ] {
        std::fs::write(&file, text_of.replace(from, to)).unwrap();
        let out = dir.path().join("bad");
        let o = fours(&[
            "report",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let said = text(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {said}");
        assert!(said.contains(says), "{to}: {said}");
        if says.starts_with("study.") {
            assert!(said.contains("small.toml"), "the file is named: {said}");
        }
        assert!(!out.exists(), "{to}: nothing written");
    }
}
