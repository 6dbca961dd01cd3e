//! `fours check`, `list`, `laws` and `plugins`: what there is, and whether a scene is valid.

use super::{fail, EXIT_INPUT};
use crate::input::{SceneError, SolveFile, StudyFile, SweepFile};
use crate::registry::{Key, Plugins};
use crate::setup;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub(super) fn check(scene: &Path, set: &[String], plugins: &Plugins) -> ExitCode {
    match setup::load(scene, set, plugins) {
        Ok(s) => {
            for w in &s.input.warnings {
                eprintln!("warning: {}: {w}", scene.display());
            }
            println!("ok: {}: {}", scene.display(), s.input.scene.description);
            ExitCode::SUCCESS
        }
        Err(e) => fail(EXIT_INPUT, &e),
    }
}

pub(super) fn list(dir: Option<PathBuf>, plugins: &Plugins) -> ExitCode {
    let dir = dir.unwrap_or_else(crate::scenes_dir);
    let mut bad = false;
    for (path, d) in describe_all(&dir, plugins) {
        let rel = path
            .strip_prefix(&dir)
            .unwrap_or(&path)
            .display()
            .to_string();
        match d {
            Ok(d) => println!("{rel:<48} {d}"),
            Err(e) => {
                bad = true;
                println!("{rel:<48} INVALID: {e}");
            }
        }
    }
    if bad {
        ExitCode::from(EXIT_INPUT)
    } else {
        ExitCode::SUCCESS
    }
}

pub(super) fn laws(plugins: &Plugins) -> ExitCode {
    for law in plugins.laws.iter() {
        println!("{:<12} {}", law.name(), law.summary());
        print_keys(law.keys());
    }
    ExitCode::SUCCESS
}

pub(super) fn plugins(plugins: &Plugins) -> ExitCode {
    let others = if plugins.engines.is_empty() {
        "; a plugin crate's binary adds others"
    } else {
        ""
    };
    println!("engines      exact (built in){others}");
    for e in &plugins.engines {
        println!("{:<12} {}", e.name(), e.summary());
        print_keys(e.keys());
    }
    if plugins.elements.is_empty() {
        println!("elements     none beyond the rig's own; a plugin crate's binary adds them");
    }
    for e in &plugins.elements {
        println!("{:<12} {}", e.name(), e.summary());
        print_keys(e.keys());
    }
    let names: Vec<&str> = plugins.recorders.iter().map(|r| r.name()).collect();
    println!("recordings   {}", names.join(", "));
    ExitCode::SUCCESS
}

fn print_keys(keys: &[Key]) {
    for k in keys {
        let need = if k.required { "required" } else { "optional" };
        println!("  {:<10} {need:<9} {}", k.name, k.doc);
    }
}

/// Every `.toml` under `dir`, sorted, with its description (or the parse error); sweep, solve
/// and study files are described as `[sweep] …`, `[solve] …`, `[study] …`.
pub fn describe_all(dir: &Path, plugins: &Plugins) -> Vec<(PathBuf, Result<String, SceneError>)> {
    let mut files = vec![];
    collect(dir, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let text = crate::input::read_text(&f).unwrap_or_default();
            let d = if SweepFile::is_sweep(&text) {
                SweepFile::load(&f).map(|s| format!("[sweep] {}", s.description))
            } else if SolveFile::is_solve(&text) {
                SolveFile::load(&f).map(|s| format!("[solve] {}", s.description))
            } else if StudyFile::is_study(&text) {
                StudyFile::load(&f).map(|s| format!("[study] {}", s.description))
            } else {
                crate::setup::load(&f, &[], plugins).map(|s| s.input.scene.description)
            };
            (f, d)
        })
        .collect()
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}
