//! Benchmarks of the exact engine (issue 2), on one core:
//! 1. Table 2.3 throughput, energy tracking off and on, recorded through a `MinMaxDecimator`;
//! 2. the Fig. 3.7 run (10⁶ s at η_s = 1000), wall time and peak RSS at 10 % and at the end;
//! 3. the same model integrated by `ode_solvers` Dopri5, restarted at every sampling instant,
//!    with the errors of both against references and the ratio of speeds.
//!
//! Run with `cargo bench -p fours-model`. Rates are given by wall time and by the thread's
//! CPU time (`/proc/thread-self/schedstat`), which stays meaningful on a loaded machine.

use fours_model::MinMaxDecimator;
use fours_model::*;
use ode_solvers::{Dopri5, OutputType, System, Vector3};
use std::hint::black_box;
use std::time::Instant;

/// Table 2.3: F̂ = 1 N, m1 = 1 kg, k = 1 N/m, η_d = 10, η_s = 1000, from rest.
const M1: f64 = 1.0;
const K: f64 = 1.0;
const F_HAT: f64 = 1.0;
const OMEGA: f64 = 10.0;
const ETA_S: f64 = 1000.0;

fn ts() -> f64 {
    Sampler::from_eta_s(ETA_S, (K / M1).sqrt()).unwrap().ts
}

fn engine(track_energy: bool) -> ExactEngine {
    ExactEngine::new(
        Plant::ideal(M1, K),
        Disturbance::harmonic(F_HAT, OMEGA),
        ts(),
        State::default(),
        track_energy,
    )
    .unwrap()
}

/// CPU time of this thread [s].
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|ns| ns.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// A field of /proc/self/status in kB.
fn status_kb(field: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .unwrap_or_default()
        .lines()
        .find(|l| l.starts_with(field))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .unwrap_or(0)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

struct Timing {
    wall: f64,
    cpu: f64,
}

fn timed(f: impl FnOnce()) -> Timing {
    let (w0, c0) = (Instant::now(), cpu_seconds());
    f();
    Timing {
        wall: w0.elapsed().as_secs_f64(),
        cpu: cpu_seconds() - c0,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs `samples` periods recording through a min/max decimator keyed on x1 that keeps
/// about 4000 rows; returns the timing and the rows kept.
fn recorded_run(mut e: ExactEngine, samples: u64) -> (Timing, usize) {
    let mut dec = MinMaxDecimator::<Sample>::new(samples / 2000);
    let mut rows = Vec::with_capacity(4100);
    let t = timed(|| {
        simulate(&mut e, &mut VelocityZeroCrossing, samples, |s, _| {
            dec.push(s.state.x1, s, |r| rows.push(*r));
            true
        })
        .unwrap();
        dec.flush(|r| rows.push(*r));
    });
    black_box(&rows);
    (t, rows.len())
}

fn throughput() {
    const SAMPLES: u64 = 20_000_000;
    const REPS: usize = 7;
    println!("## 1. Table 2.3 scene, velocity law, MinMaxDecimator<Sample> keyed on x1");
    println!("   {SAMPLES} samples per run, {REPS} runs, median (min .. max) [M samples/s]");
    for track in [false, true] {
        let (mut wall, mut cpu) = (vec![], vec![]);
        let mut kept = 0;
        for _ in 0..REPS {
            let (t, rows) = recorded_run(engine(track), SAMPLES);
            wall.push(SAMPLES as f64 / t.wall / 1e6);
            cpu.push(SAMPLES as f64 / t.cpu / 1e6);
            kept = rows;
        }
        let range = |v: &[f64]| {
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            format!("{lo:.1} .. {hi:.1}")
        };
        println!(
            "   energy tracking {:>3}: wall {:.1} ({}), cpu {:.1} ({}), {kept} rows kept",
            if track { "on" } else { "off" },
            median(wall.clone()),
            range(&wall),
            median(cpu.clone()),
            range(&cpu),
        );
    }
}

fn long_run() {
    let ts = ts();
    let samples = Sampler { ts }.periods_in(1e6);
    let tenth = samples / 10;
    // Start the peak-RSS count here (Linux ≥ 4.0): part 1 must not set it.
    let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    println!("## 2. Fig. 3.7: 10^6 s at eta_s = 1000 from rest, energy tracking on");
    println!("   {samples} samples, MinMaxDecimator<Sample> keyed on x1 (peak RSS reset: {reset})");
    let mut e = engine(true);
    let mut dec = MinMaxDecimator::<Sample>::new(samples / 2000);
    let mut rows: Vec<Sample> = Vec::with_capacity(4100);
    let mut at_tenth = (0, 0, 0.0);
    let start = Instant::now();
    let t = timed(|| {
        simulate(&mut e, &mut VelocityZeroCrossing, samples, |s, _| {
            dec.push(s.state.x1, s, |r| rows.push(*r));
            if s.n == tenth {
                at_tenth = (
                    status_kb("VmHWM:"),
                    status_kb("VmRSS:"),
                    start.elapsed().as_secs_f64(),
                );
            }
            true
        })
        .unwrap();
        dec.flush(|r| rows.push(*r));
    });
    let last = e.sample();
    let peak_u2 = rows.iter().map(|r| r.u2.abs()).fold(0.0, f64::max);
    let saturated = rows
        .iter()
        .find(|r| r.u2.abs() >= 0.99 * peak_u2)
        .map_or(f64::NAN, |r| r.t);
    println!(
        "   wall {:.2} s (cpu {:.2} s) = {:.1} M samples/s; {} rows kept",
        t.wall,
        t.cpu,
        samples as f64 / t.wall / 1e6,
        rows.len()
    );
    println!(
        "   VmHWM at 10 % ({:.2} s): {} kB (VmRSS {} kB); at the end: {} kB (VmRSS {} kB)",
        at_tenth.2,
        at_tenth.0,
        at_tenth.1,
        status_kb("VmHWM:"),
        status_kb("VmRSS:")
    );
    println!(
        "   t = {:.1} s: x1 = {:.4} m, u1 = {:.4} m, u2 = {:.4} m; max |u2| = {:.4} m, \
         first within 1 % of it at t = {:.3e} s",
        last.t, last.state.x1, last.u1, last.u2, peak_u2, saturated
    );
}

/// The Table 2.3 model in the thesis state y = (x1, ẋ1, x2) (Eq. 2.7, 2.8, 2.14) with the
/// switch state held over the period: K1 holds x2, K2 holds u1 = x1 − x2.
#[derive(Copy, Clone)]
struct Held(SwitchState);

impl System<f64, Vector3<f64>> for Held {
    fn system(&self, t: f64, y: &Vector3<f64>, dy: &mut Vector3<f64>) {
        let (x1, v1, x2) = (y[0], y[1], y[2]);
        let (spring, dx2) = match self.0 {
            SwitchState::K1 => (K * (x1 - x2), 0.0),
            _ => (K * x2, v1),
        };
        dy[0] = v1;
        dy[1] = (F_HAT * (OMEGA * t).sin() - spring) / M1;
        dy[2] = dx2;
    }
}

/// States at every sampling instant.
type Trajectory = Vec<[f64; 3]>;

fn exact_trajectory(samples: u64) -> Trajectory {
    let mut e = engine(false);
    let mut out = Vec::with_capacity(samples as usize + 1);
    simulate(&mut e, &mut VelocityZeroCrossing, samples, |s, _| {
        out.push([s.state.x1, s.state.v1, s.state.x2]);
        true
    })
    .unwrap();
    out
}

/// Dopri5 restarted at every sampling instant, where the law switches (its event
/// location); returns the trajectory and the mean number of right-hand-side evaluations
/// per period.
fn dopri_trajectory(samples: u64, tol: f64) -> (Trajectory, f64) {
    let ts = ts();
    let mut law = VelocityZeroCrossing;
    let mut y = Vector3::new(0.0, 0.0, 0.0);
    let mut out = Vec::with_capacity(samples as usize + 1);
    let mut evals = 0u64;
    for n in 0..=samples {
        out.push([y[0], y[1], y[2]]);
        if n == samples {
            break;
        }
        let (t0, t1) = (n as f64 * ts, (n + 1) as f64 * ts);
        let obs = Observation {
            n,
            t: t0,
            x1: y[0],
            v1: y[1],
            x2: y[2],
            ..Observation::default()
        };
        let held = Held(law.decide(&obs).state);
        let mut stepper = Dopri5::new(held, t0, t1, ts, y, tol, tol);
        stepper.set_output(OutputType::Sparse);
        evals += stepper.integrate().expect("Dopri5").num_eval as u64;
        y = *stepper.y_out().last().expect("one step at least");
    }
    (out, evals as f64 / samples as f64)
}

/// Largest |a − b| of each component over the run.
fn max_error(a: &Trajectory, b: &Trajectory) -> [f64; 3] {
    let mut e = [0.0f64; 3];
    for (ra, rb) in a.iter().zip(b) {
        for i in 0..3 {
            e[i] = e[i].max((ra[i] - rb[i]).abs());
        }
    }
    e
}

fn versus_dopri5() {
    const SAMPLES: u64 = 100_000;
    const REFERENCE_TOL: f64 = 1e-14;
    println!("## 3. Table 2.3 scene, {SAMPLES} samples: exact engine against Dopri5 (ode_solvers)");
    let exact = exact_trajectory(SAMPLES);
    let engine_rate = median(
        (0..15)
            .map(|_| {
                let t = timed(|| {
                    black_box(exact_trajectory(SAMPLES));
                });
                SAMPLES as f64 / t.wall
            })
            .collect(),
    );
    let (reference, ref_evals) = dopri_trajectory(SAMPLES, REFERENCE_TOL);
    let e = max_error(&exact, &reference);
    println!(
        "   exact engine: {:.1} M samples/s (wall); max |engine - Dopri5(tol {REFERENCE_TOL:e}, \
         {ref_evals:.1} evals/period)|: x1 {:.2e} m, v1 {:.2e} m/s, x2 {:.2e} m",
        engine_rate / 1e6,
        e[0],
        e[1],
        e[2]
    );
    println!("   Dopri5 rtol = atol | evals/period | samples/s (wall) | engine/Dopri5 | max |Dopri5 - engine| x1, v1, x2 | vs Dopri5(1e-14)");
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let mut evals = 0.0;
        let mut traj = vec![];
        let t = timed(|| (traj, evals) = dopri_trajectory(SAMPLES, tol));
        let rate = SAMPLES as f64 / t.wall;
        let e = max_error(&traj, &exact);
        let r = max_error(&traj, &reference);
        println!(
            "   {tol:>8.0e} | {evals:>5.1} | {:>9.3e} | {:>7.0} | {:.2e}, {:.2e}, {:.2e} | {:.2e}, {:.2e}, {:.2e}",
            rate,
            engine_rate / rate,
            e[0],
            e[1],
            e[2],
            r[0],
            r[1],
            r[2]
        );
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    println!(
        "# fours-model exact engine benchmark ({} logical CPUs, load average {})",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load_average()
    );
    throughput();
    long_run();
    versus_dopri5();
    println!("# load average at the end: {}", load_average());
}
