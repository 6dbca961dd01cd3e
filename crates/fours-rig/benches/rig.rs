//! Speed of the multibody rig (issue 3), on one core, `cargo bench -p fours-rig`:
//! 1. baselines: bare rapier3d-f64, two dynamic bodies on four revolute impulse joints (two
//!    bearings per body) at the default solver settings and with 1 solver iteration, and the
//!    rig's own rapier world (`RigWorld`: two locked rotors, a dry-friction row each) alone, per
//!    solver iteration count;
//! 2. the bevy schedule's overhead: the Fig. 4.20 app with every stage switched off by a run
//!    condition (the executor alone), with the physics stage off (executor + sense, control,
//!    actuate, record), and whole;
//! 3. the Fig. 4.20 scene (`RigConfig::fig_4_20`, 120 s) per steps per sample and solver
//!    iterations: µs per step and the real-time factor.
//!
//! Figures by wall time and by the thread's CPU time (`/proc/thread-self/schedstat`), which
//! stays meaningful on a loaded machine, as the median (minimum) of five runs, and heap
//! allocations per step (a counting global allocator); the load average is printed first.

use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use bevy::ecs::schedule::IntoScheduleConfigs;
use fours_model::VelocityZeroCrossing;
use fours_rig::RigStep;
use fours_rig::{build_app, run_rig, Dof, RigConfig, RigWorld, Stage};
use rapier3d_f64::prelude::*;

/// The system allocator, counting allocations (for allocations per step).
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// CPU time of this thread [s].
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|ns| ns.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// (wall seconds, CPU seconds, allocations) of `f`.
fn timed(f: impl FnOnce()) -> (f64, f64, u64) {
    let (w0, c0, a0) = (
        Instant::now(),
        cpu_seconds(),
        ALLOCATIONS.load(Ordering::Relaxed),
    );
    f();
    (
        w0.elapsed().as_secs_f64(),
        cpu_seconds() - c0,
        ALLOCATIONS.load(Ordering::Relaxed) - a0,
    )
}

/// Each figure is measured this many times; the median and the minimum are printed (the
/// minimum is the least disturbed by the other loads on the machine).
const REPEATS: usize = 5;

/// (median, minimum) of `REPEATS` runs of `f`, per wall, CPU and allocations.
fn repeated(f: impl Fn() -> (f64, f64, u64)) -> [(f64, f64); 3] {
    let runs: Vec<(f64, f64, u64)> = (0..REPEATS).map(|_| f()).collect();
    let stat = |g: &dyn Fn(&(f64, f64, u64)) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(g).collect();
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[0])
    };
    [stat(&|r| r.0), stat(&|r| r.1), stat(&|r| r.2 as f64)]
}

fn per_step(label: &str, steps: u64, f: impl Fn() -> (f64, f64, u64)) {
    let [wall, cpu, allocs] = repeated(f);
    let us = |x: f64| x / steps as f64 * 1e6;
    println!(
        "{label}: {:.2} ({:.2}) us/step CPU, {:.2} ({:.2}) wall, {:.2} allocations/step",
        us(cpu.0),
        us(cpu.1),
        us(wall.0),
        us(wall.1),
        allocs.0 / steps as f64
    );
}

const STEPS: u64 = 100_000;

/// Two rotors on four revolute impulse joints about y: base → shaft and shaft → plate, each
/// held by two bearings 0.1 m apart; spring-like torques keep them moving.
fn bare_impulse(iterations: Option<usize>) -> (f64, f64, u64) {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    w.integration_parameters.dt = 1e-3;
    if let Some(n) = iterations {
        w.integration_parameters.num_solver_iterations = n;
    }
    let rotor = |j: f64| {
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                1.0,
                Vector::new(j, j, j),
            ))
            .can_sleep(false)
    };
    let base = w.insert_body(RigidBodyBuilder::fixed());
    let shaft = w.insert_body(rotor(0.008));
    let plate = w.insert_body(rotor(0.121));
    for (a, b) in [(base, shaft), (shaft, plate)] {
        for y in [-0.05, 0.05] {
            let anchor = Vector::new(0.0, y, 0.0);
            w.insert_impulse_joint(
                a,
                b,
                RevoluteJointBuilder::new(Vector::Y)
                    .local_anchor1(anchor)
                    .local_anchor2(anchor),
            );
        }
    }
    w.bodies[plate].set_angvel(Vector::Y * 1.0, true);
    timed(|| {
        for _ in 0..STEPS {
            let (a1, a2) = (
                w.bodies[plate].rotation().to_scaled_axis().y,
                w.bodies[shaft].rotation().to_scaled_axis().y,
            );
            for (h, m) in [(plate, -0.15 * (a1 - a2)), (shaft, -0.156 * a2)] {
                let rb = &mut w.bodies[h];
                rb.reset_torques(false);
                rb.add_torque(Vector::Y * m, true);
            }
            w.step();
        }
        black_box(w.bodies[plate].angvel());
    })
}

/// The rig's rapier world alone: explicit spring torques, per-DoF damping and dry friction set
/// every step as the physics stage does.
fn bare_rig_world(iterations: usize) -> (f64, f64, u64) {
    let mut rig = RigWorld::new(0.121, 0.008, None, 1e-3, iterations, false);
    rig.set_state(Dof::Plate, 0.0, 1.0);
    timed(|| {
        for _ in 0..STEPS {
            let (q2, _) = rig.dof(Dof::Shaft);
            let (q1, _) = rig.dof(Dof::Plate);
            rig.set_torques(-0.15 * q1, 0.15 * q1 - 0.156 * q2);
            for d in [Dof::Shaft, Dof::Plate] {
                rig.set_friction(d, 0.009);
                rig.set_damping(d, 0.006);
            }
            rig.step();
        }
        black_box(rig.angles());
    })
}

/// The Fig. 4.20 app at its default step with the `off` stages switched off.
fn app_with_stages_off(off: &[Stage]) -> (f64, f64, u64) {
    let mut app = build_app(RigConfig::fig_4_20(), Box::new(VelocityZeroCrossing)).unwrap();
    for s in off {
        app.configure_sets(RigStep, s.clone().run_if(|| false));
    }
    timed(|| {
        for _ in 0..STEPS {
            app.update();
        }
    })
}

fn main() {
    println!("load average {}", load_average());
    println!("\n1. baselines, dt = 1 ms, {STEPS} steps");
    per_step(
        "bare rapier, 2 bodies + 4 revolute impulse joints, default solver (4 iterations)",
        STEPS,
        || bare_impulse(None),
    );
    per_step(
        "bare rapier, 2 bodies + 4 revolute impulse joints, 1 solver iteration",
        STEPS,
        || bare_impulse(Some(1)),
    );
    for it in [4, 2, 1] {
        per_step(
            &format!("rig world alone (RigWorld), {it} solver iterations"),
            STEPS,
            || bare_rig_world(it),
        );
    }

    println!("\n2. bevy schedule, Fig. 4.20 app at its default step, {STEPS} steps");
    use Stage::*;
    let all = [Sense, Control, Actuate, Physics, Record];
    per_step("every stage off (executor alone)", STEPS, || {
        app_with_stages_off(&all)
    });
    per_step("physics stage off", STEPS, || {
        app_with_stages_off(&[Physics])
    });
    per_step("whole app", STEPS, || app_with_stages_off(&[]));

    println!("\n3. Fig. 4.20 scene, 120 s, EM clutches, motor current loop, encoders");
    let default = RigConfig::fig_4_20();
    let (m0, it0) = (default.steps_per_sample, default.solver_iterations);
    let runs = [7u32, 14, 28, 56, 112, 224]
        .map(|m| (m, it0, true))
        .into_iter()
        .chain(
            [1, 2, 3, 4]
                .into_iter()
                .filter(|&it| it != it0)
                .map(|it| (m0, it, true)),
        )
        .chain([(m0, it0, false)]);
    for (m, it, ring) in runs {
        let mut cfg = RigConfig::fig_4_20();
        cfg.steps_per_sample = m;
        cfg.solver_iterations = it;
        if !ring {
            cfg.ring = None;
            print!("ring lumped into the shaft: ");
        }
        let steps = (cfg.duration / cfg.dt()).floor() as u64;
        let t = cfg.duration;
        let run = || {
            let cfg = cfg.clone();
            timed(|| {
                run_rig(cfg, Box::new(VelocityZeroCrossing), |_| {}, |_| {}).unwrap();
            })
        };
        let [wall, cpu, allocs] = repeated(run);
        let us = |x: f64| x / steps as f64 * 1e6;
        println!(
            "steps/sample {m:3}, {it} iterations: {:.2} ({:.2}) us/step CPU, {:.2} ({:.2}) wall, \
             {:.2} allocations/step; real time {:.0}x ({:.0}x) CPU, {:.0}x ({:.0}x) wall",
            us(cpu.0),
            us(cpu.1),
            us(wall.0),
            us(wall.1),
            allocs.0 / steps as f64,
            t / cpu.0,
            t / cpu.1,
            t / wall.0,
            t / wall.1
        );
    }
    println!("\nload average {}", load_average());
}
