//! The human summary of a run, as `fours run` prints it.

use super::Summary;
use crate::setup::Setup;
use std::io::Write;

/// Writes the human summary of a run.
pub fn print_summary(out: &mut impl Write, setup: &Setup, s: &Summary) -> std::io::Result<()> {
    let loaded = &setup.input;
    let p = &loaded.scene.plant;
    let (len, vel) = if p.rotational {
        ("rad", "rad/s")
    } else {
        ("m", "m/s")
    };
    let l = &s.last;
    writeln!(
        out,
        "scene      {} — {}",
        loaded.path.display(),
        loaded.scene.description
    )?;
    writeln!(
        out,
        "clock      ω0 = {:.6} rad/s, T_s = {:.6e} s, {} samples to t = {:.6} s in {:.3} s ({:.3e} samples/s)",
        s.omega0,
        s.ts,
        s.samples_run,
        l.t,
        s.wall_seconds,
        s.samples_run as f64 / s.wall_seconds.max(1e-9)
    )?;
    let metric = |name| s.metrics.get(name).unwrap_or(f64::NAN);
    writeln!(
        out,
        "switching  {} switches, at {:.2} % of the samples",
        metric("switches"),
        100.0 * metric("switch_fraction")
    )?;
    writeln!(
        out,
        "final      x1 = {:.6e} {len}, v1 = {:.6e} {vel}, u1 = {:.6e} {len}, u2 = {:.6e} {len}",
        l.state.x1, l.state.v1, l.u1, l.u2
    )?;
    writeln!(
        out,
        "late peak  max |x1| over the last tenth of the run = {:.6e} {len}",
        metric("x1_late_peak")
    )?;
    let b = &l.books;
    writeln!(
        out,
        "energy     springs {:.6e} J, kinetic {:.6e} J; work of the disturbance {:.6e} J; lost: viscous {:.3e}, Coulomb {:.3e}, clutch {:.3e} J",
        l.spring1 + l.spring2,
        l.kinetic,
        b.work_disturbance,
        b.viscous,
        b.coulomb,
        b.clutch
    )?;
    if s.rows_written > 0 {
        writeln!(out, "csv        {} rows", s.rows_written)?;
    }
    for n in &s.notes {
        writeln!(out, "{n}")?;
    }
    let metrics: Vec<String> = s
        .metrics
        .0
        .iter()
        .map(|(n, v)| format!("{n} = {v:.6e}"))
        .collect();
    writeln!(out, "metrics    {}", metrics.join(", "))?;
    for r in &s.recordings {
        writeln!(out, "recording  {}", r.display())?;
    }
    if s.interrupted {
        writeln!(
            out,
            "interrupted at t = {:.6} s; the outputs hold everything up to there",
            l.t
        )?;
    }
    Ok(())
}
