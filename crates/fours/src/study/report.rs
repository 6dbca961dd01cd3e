//! `fours report STUDY.toml`: one design question, one command, one report. The study's
//! cases run once per variant (the headline table, with each variant's change to the
//! baseline), its operating-range sweeps draw a line per variant, its tolerances give the
//! variants' distributions side by side; all of it goes into a self-contained HTML page (the
//! figures embedded) and its Markdown twin, beside the tables and figures, with the commands
//! that reproduce each part.

use super::draws::Draws;
use super::stats;
use super::sweep::{self, Sweep, SweepError};
use crate::input::{Dist, SpecError, StudyFile, Variant, Vary};
use crate::plot;
use crate::registry::{describe, Plugins};
use crate::run::Interrupt;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a part of the study is.
enum Kind {
    Cases,
    Range,
    Tolerances,
}

/// One part of the study: a sweep with its title, table name and the command that
/// reproduces it.
struct Part {
    kind: Kind,
    title: String,
    slug: String,
    sweep: Sweep,
    command: String,
}

/// The work ahead, said before it starts.
pub struct Estimate {
    pub runs: u64,
    /// On `jobs` threads at the engines' usual rates [s].
    pub seconds: f64,
}

/// What a report wrote and how its runs ended.
pub struct Report {
    pub html: PathBuf,
    pub markdown: PathBuf,
    /// Tables and figures beside the report.
    pub files: Vec<PathBuf>,
    pub runs: u64,
    pub not_ok: u64,
    pub interrupted: bool,
    pub wall_seconds: f64,
}

/// A path with its `.` and `..` taken out, as far as they go (`scenes/studies/../rig/x` is
/// `scenes/rig/x`), for the commands a reader copies.
fn tidy(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = vec![];
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out.iter().collect()
}

/// A shell word: quoted when it holds anything but plain characters.
fn word(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "-_.=/:+,".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn command(
    scenes: &[PathBuf],
    set: &[String],
    variants: &[Variant],
    rest: &[String],
    metrics: &[String],
) -> String {
    let mut c = vec!["fours".to_string(), "sweep".into()];
    c.extend(scenes.iter().map(|s| word(&tidy(s).display().to_string())));
    for o in set {
        c.extend(["--set".into(), word(o)]);
    }
    for v in variants {
        c.extend([
            "--variant".into(),
            word(&format!("{}: {}", v.name, v.set.join("; "))),
        ]);
    }
    c.extend(rest.iter().map(|r| word(r)));
    c.extend(["--metric".into(), metrics.join(",")]);
    c.join(" ")
}

/// A study read and set up, ready to run.
pub struct Study {
    path: PathBuf,
    file: StudyFile,
    parts: Vec<Part>,
    /// Where the cases' runs are recorded.
    record: Option<PathBuf>,
}

impl Study {
    /// Reads the study file and sets up every part (every corner of every grid checked); the
    /// cases' runs are recorded into `record` when given.
    pub fn new(
        path: &Path,
        record: Option<&Path>,
        plugins: &Plugins,
        interrupt: &Interrupt,
    ) -> Result<Self, SweepError> {
        let file = StudyFile::load(path)?;
        let s = &file.study;
        let variants = file.variants();
        let sweep_of = |scenes: &[PathBuf], set: Vec<String>, vary: Vec<Vary>, draws| {
            Sweep::new(
                scenes,
                set,
                variants.clone(),
                vary,
                draws,
                &s.metrics,
                plugins,
                interrupt,
            )
        };
        let mut cases = sweep_of(&s.cases, s.set.clone(), vec![], None)?;
        if let Some(dir) = record {
            cases = cases.recording_into(dir);
        }
        let mut parts = vec![Part {
            kind: Kind::Cases,
            title: "Headline metrics".into(),
            slug: "cases".into(),
            sweep: cases,
            command: command(&s.cases, &s.set, &variants, &[], &s.metrics),
        }];
        for (i, w) in s.sweeps.iter().enumerate() {
            let vary = w
                .vary
                .iter()
                .map(|v| Vary::parse(v))
                .collect::<Result<Vec<_>, SpecError>>()?;
            let set = [s.set.clone(), w.set.clone()].concat();
            let rest: Vec<String> = w
                .vary
                .iter()
                .flat_map(|v| ["--vary".into(), v.clone()])
                .collect();
            parts.push(Part {
                kind: Kind::Range,
                title: w.title.clone(),
                slug: format!("range-{}", i + 1),
                command: command(
                    std::slice::from_ref(&w.scene),
                    &set,
                    &variants,
                    &rest,
                    &s.metrics,
                ),
                sweep: sweep_of(std::slice::from_ref(&w.scene), set, vary, None)?,
            });
        }
        if let Some(t) = &s.tolerances {
            let dists = t
                .dists
                .iter()
                .map(|d| Dist::parse(d))
                .collect::<Result<Vec<_>, SpecError>>()?;
            let set = [s.set.clone(), t.set.clone()].concat();
            let mut rest = vec![
                "--samples".to_string(),
                t.samples.to_string(),
                "--seed".into(),
                t.seed.to_string(),
            ];
            for d in &t.dists {
                rest.extend(["--dist".into(), d.clone()]);
            }
            parts.push(Part {
                kind: Kind::Tolerances,
                title: format!("Tolerances: {} draws", t.samples),
                slug: "tolerances".into(),
                command: command(
                    std::slice::from_ref(&t.scene),
                    &set,
                    &variants,
                    &rest,
                    &s.metrics,
                ),
                sweep: sweep_of(
                    std::slice::from_ref(&t.scene),
                    set,
                    vec![],
                    Some(Draws::new(t.samples, t.seed, dists)),
                )?,
            });
        }
        Ok(Study {
            path: path.to_path_buf(),
            file,
            parts,
            record: record.map(Path::to_path_buf),
        })
    }

    /// The study's runs and their duration on `jobs` threads at the engines' usual rates.
    pub fn estimate(&self, jobs: usize) -> Estimate {
        Estimate {
            runs: self.parts.iter().map(|p| p.sweep.len()).sum(),
            seconds: self
                .parts
                .iter()
                .map(|p| p.sweep.estimate_seconds())
                .sum::<f64>()
                / jobs.max(1) as f64,
        }
    }

    /// Runs every part into `out` and writes `report.html` and `report.md` there.
    pub fn run(&self, out: &Path, jobs: usize) -> Result<Report, SweepError> {
        let start = Instant::now();
        let mut files = vec![];
        let (mut runs, mut not_ok, mut interrupted) = (0, 0, false);
        let mut sections = vec![];
        for part in &self.parts {
            let table = out.join(format!("{}.csv", part.slug));
            let r = sweep::execute(&part.sweep, None, jobs, &table, false, true)?;
            runs += r.runs;
            not_ok += r.not_ok;
            files.extend(r.files.iter().cloned());
            if r.interrupted {
                interrupted = true;
                break;
            }
            let figures = match part.kind {
                Kind::Cases => vec![],
                Kind::Range => plot::sweep::plot_table(&table, out).map_err(fig_error(&table))?,
                Kind::Tolerances => match stats::summarize(&table)? {
                    None => vec![],
                    Some(d) => {
                        files.push(d.file.clone());
                        let series: Vec<(&str, &str, &[f64])> = d
                            .series
                            .iter()
                            .map(|s| (s.group.as_str(), s.metric.as_str(), &s.values[..]))
                            .collect();
                        plot::sweep::plot_histograms(&part.slug, out, &series)
                            .map_err(fig_error(&table))?
                    }
                },
            };
            files.extend(figures.iter().cloned());
            sections.push((part, table, figures));
        }
        let wall = start.elapsed().as_secs_f64();
        let doc = self.document(&sections, out, wall, runs)?;
        let html = out.join("report.html");
        let markdown = out.join("report.md");
        write(&markdown, &doc.markdown())?;
        write(&html, &doc.html())?;
        Ok(Report {
            html,
            markdown,
            files,
            runs,
            not_ok,
            interrupted,
            wall_seconds: wall,
        })
    }

    fn document(
        &self,
        sections: &[(&Part, PathBuf, Vec<PathBuf>)],
        out: &Path,
        wall: f64,
        runs: u64,
    ) -> Result<Doc, SweepError> {
        let f = &self.file;
        let mut doc = Doc::default();
        doc.title = f.description.clone();
        doc.blocks.push(Block::Text(f.question.clone()));
        let mut variants = vec![vec!["variant".into(), "overrides".into()]];
        variants.push(vec![
            Variant::BASELINE.into(),
            "the scenes as they are".into(),
        ]);
        for v in f.variants() {
            variants.push(vec![v.name.clone(), v.set.join("; ")]);
        }
        doc.blocks.push(Block::Table(variants));
        doc.blocks.push(Block::Text(format!(
            "{runs} runs in {wall:.1} s, from `{}` (fours {}, git {}).",
            self.path.display(),
            env!("CARGO_PKG_VERSION"),
            crate::GIT_REVISION
        )));
        for (part, table, figures) in sections {
            doc.blocks.push(Block::Heading(part.title.clone()));
            if let Kind::Cases = part.kind {
                doc.blocks
                    .push(Block::Table(headline(table, &f.study.metrics)?));
                doc.blocks.push(Block::Text(
                    "Δ: the variant's value minus the baseline's; ×: divided by it.".into(),
                ));
                if let Some(dir) = &self.record {
                    doc.blocks.push(Block::Text(format!(
                        "Each case's runs are recorded in `{0}` (`<case>-<variant>.rrd` and `.mcap`), each its own recording named after its variant under its case as the application: `rerun {0}/*.rrd` opens them side by side.",
                        rel(dir, out)
                    )));
                }
            }
            if let Kind::Tolerances = part.kind {
                let stats = stats::stats_path(table);
                doc.blocks.push(Block::Table(read_rows(&stats, true)?));
            }
            // The metrics' own figures: a line per variant shows the changes already.
            let own_figure = |p: &&PathBuf| {
                let name = p
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into());
                name.ends_with(".png") && !name.contains("_diff") && !name.contains("_ratio")
            };
            for fig in figures.iter().filter(own_figure) {
                doc.blocks.push(Block::Figure(fig.clone()));
            }
            doc.blocks.push(Block::Text(format!(
                "Table: [{0}]({0}). Reproduce with:",
                rel(table, out)
            )));
            doc.blocks.push(Block::Code(part.command.clone()));
        }
        doc.blocks.push(Block::Heading("Scenes as run".into()));
        let mut shown: Vec<PathBuf> = vec![];
        for (part, _, _) in sections {
            for scene in part.sweep.scene_paths() {
                if shown.contains(scene) {
                    continue;
                }
                shown.push(scene.clone());
                let text = std::fs::read_to_string(scene).unwrap_or_default();
                doc.blocks.push(Block::Text(format!(
                    "`{}` (the baseline; each variant applies its overrides and the study's `set` on top: {}):",
                    tidy(scene).display(),
                    if f.study.set.is_empty() {
                        "none".into()
                    } else {
                        f.study.set.join("; ")
                    }
                )));
                doc.blocks.push(Block::Code(text));
            }
        }
        Ok(doc)
    }
}

fn fig_error(table: &Path) -> impl Fn(plot::PlotError) -> SweepError + '_ {
    move |e| SweepError::Table(super::table::table_error(table, e))
}

fn write(path: &Path, text: &str) -> Result<(), SweepError> {
    let part = crate::run::partial(path);
    std::fs::write(&part, text)
        .and_then(|()| std::fs::rename(&part, path))
        .map_err(|e| SweepError::Table(super::table::table_error(path, e)))
}

/// `path` relative to `base` when it is inside it.
fn rel(path: &Path, base: &Path) -> String {
    path.strip_prefix(base)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// A number as a table shows it: four significant digits.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor();
    if (-3.0..5.0).contains(&e) {
        format!("{:.*}", (3.0 - e).max(0.0) as usize, v)
    } else {
        format!("{v:.3e}")
    }
}

/// Every row of a CSV table, numbers to four significant digits (with its header first when
/// `header`).
fn read_rows(path: &Path, header: bool) -> Result<Vec<Vec<String>>, SweepError> {
    let err = |e: csv::Error| SweepError::Table(super::table::table_error(path, e));
    let mut r = csv::Reader::from_path(path).map_err(err)?;
    let mut rows = vec![];
    if header {
        rows.push(
            r.headers()
                .map_err(err)?
                .iter()
                .map(str::to_string)
                .collect(),
        );
    }
    for rec in r.records() {
        let rec = rec.map_err(err)?;
        rows.push(
            rec.iter()
                .map(|c| c.parse::<f64>().map_or(c.to_string(), sig))
                .collect(),
        );
    }
    Ok(rows)
}

/// The headline table of the cases: a row per case and variant, per metric its value and,
/// for the variants, Δ and × to the baseline.
fn headline(table: &Path, metrics: &[String]) -> Result<Vec<Vec<String>>, SweepError> {
    let err = |e: csv::Error| SweepError::Table(super::table::table_error(table, e));
    let mut r = csv::Reader::from_path(table).map_err(err)?;
    let h: Vec<String> = r
        .headers()
        .map_err(err)?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |n: &str| h.iter().position(|x| x == n);
    let metrics: Vec<&str> = metrics
        .iter()
        .flat_map(|m| m.split(','))
        .map(str::trim)
        .collect();
    let mut head = vec!["case".to_string(), "variant".into()];
    for m in &metrics {
        let unit = describe(m)
            .and_then(|d| d.rsplit_once('[').map(|(_, u)| format!(" [{}", u)))
            .unwrap_or_default();
        head.extend([format!("{m}{unit}"), "Δ".into(), "×".into()]);
    }
    let mut rows = vec![];
    for rec in r.records() {
        let rec = rec.map_err(err)?;
        let get = |n: &str| col(n).and_then(|i| rec.get(i)).unwrap_or("");
        let case = match col("scene") {
            Some(i) => rec[i].to_string(),
            None => "the case".into(),
        };
        let variant = get("variant").to_string();
        let mut row = vec![case, variant.clone()];
        for m in &metrics {
            let num = |n: &str| get(n).parse::<f64>().map_or(String::new(), sig);
            row.push(num(m));
            if variant == Variant::BASELINE {
                row.extend([String::new(), String::new()]);
            } else {
                row.push(num(&format!("{m}_diff")));
                row.push(num(&format!("{m}_ratio")));
            }
        }
        rows.push(row);
    }
    // By case in the study's order, the baseline first in each (the table's runs go by
    // variant).
    let mut cases: Vec<String> = vec![];
    for r in &rows {
        if !cases.contains(&r[0]) {
            cases.push(r[0].clone());
        }
    }
    rows.sort_by_key(|r| cases.iter().position(|c| *c == r[0]));
    rows.insert(0, head);
    Ok(rows)
}

/// The report's content, written as HTML or Markdown.
#[derive(Default)]
struct Doc {
    title: String,
    blocks: Vec<Block>,
}

enum Block {
    Heading(String),
    Text(String),
    Table(Vec<Vec<String>>),
    Figure(PathBuf),
    Code(String),
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Inline Markdown of the texts: `code` and [text](link).
fn inline_html(s: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    for (i, part) in s.split('`').enumerate() {
        if i > 0 {
            out += if code { "</code>" } else { "<code>" };
            code = !code;
        }
        if code {
            out += &escape(part);
            continue;
        }
        let mut rest = part;
        while let Some(open) = rest.find('[') {
            let Some(mid) = rest[open..].find("](").map(|m| open + m) else {
                break;
            };
            let Some(close) = rest[mid..].find(')').map(|c| mid + c) else {
                break;
            };
            out += &escape(&rest[..open]);
            let (text, link) = (&rest[open + 1..mid], &rest[mid + 2..close]);
            let _ = write!(out, "<a href=\"{}\">{}</a>", escape(link), escape(text));
            rest = &rest[close + 1..];
        }
        out += &escape(rest);
    }
    if code {
        out += "</code>";
    }
    out
}

impl Doc {
    fn markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        for b in &self.blocks {
            match b {
                Block::Heading(h) => {
                    let _ = writeln!(s, "## {h}\n");
                }
                Block::Text(t) => {
                    let _ = writeln!(s, "{t}\n");
                }
                Block::Table(rows) => {
                    for (i, r) in rows.iter().enumerate() {
                        let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
                        let _ = writeln!(s, "| {} |", cells.join(" | "));
                        if i == 0 {
                            let _ = writeln!(s, "|{}", "---|".repeat(r.len()));
                        }
                    }
                    s.push('\n');
                }
                Block::Figure(p) => {
                    let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
                    let name = name.unwrap_or_default();
                    let _ = writeln!(s, "![{name}]({name})\n");
                }
                Block::Code(c) => {
                    let _ = writeln!(s, "```\n{}\n```\n", c.trim_end());
                }
            }
        }
        s
    }

    /// A self-contained page: every figure embedded as a PNG data URI.
    fn html(&self) -> String {
        use base64::Engine as _;
        let mut s =
            String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        let _ = writeln!(s, "<title>{}</title>", escape(&self.title));
        s += "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}\
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:.2em .5em;text-align:right}\
th{background:#eee}img{max-width:100%}pre{background:#f4f4f4;padding:.6em;overflow-x:auto}</style>\n";
        s += "</head>\n<body>\n";
        let _ = writeln!(s, "<h1>{}</h1>", escape(&self.title));
        for b in &self.blocks {
            match b {
                Block::Heading(h) => {
                    let _ = writeln!(s, "<h2>{}</h2>", escape(h));
                }
                Block::Text(t) => {
                    let _ = writeln!(s, "<p>{}</p>", inline_html(t));
                }
                Block::Table(rows) => {
                    s += "<table>\n";
                    for (i, r) in rows.iter().enumerate() {
                        let tag = if i == 0 { "th" } else { "td" };
                        s += "<tr>";
                        for c in r {
                            let _ = write!(s, "<{tag}>{}</{tag}>", escape(c));
                        }
                        s += "</tr>\n";
                    }
                    s += "</table>\n";
                }
                Block::Figure(p) => {
                    let data = std::fs::read(p).unwrap_or_default();
                    let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
                    let _ = writeln!(
                        s,
                        "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption></figure>",
                        escape(&name.unwrap_or_default()),
                        base64::engine::general_purpose::STANDARD.encode(data)
                    );
                }
                Block::Code(c) => {
                    let _ = writeln!(s, "<pre><code>{}</code></pre>", escape(c.trim_end()));
                }
            }
        }
        s += "</body>\n</html>\n";
        s
    }
}
