//! Ours against what a user would write instead, measured in one run (issue 19):
//! Fig. 3.7 (1.59·10⁸ samples) through `fours run` (without and with its recordings) against a
//! minimal hand-written exact map of the same model, law and forcing, with no books.
//!
//! `cargo bench -p fours --bench peers` prints each figure, the peer's beside it and the ratio.
//! The rig's peer, MuJoCo driven from Python, is benches/mujoco/run.sh.

use std::process::Command;
use std::time::Instant;

const SCENE: &str = "scenes/thesis/fig-3.7-extended.toml";

/// The ideal 4S of Fig. 3.7: m1 = 1 kg, k1 = k2 = 1 N/m, F = sin(10 t) N, η_s = 1000, t_end.
const M1: f64 = 1.0;
const K: f64 = 1.0;
const F_HAT: f64 = 1.0;
const OMEGA: f64 = 10.0;
const T_END: f64 = 1_000_020.0;

/// The end of the peer's run.
#[derive(Debug)]
struct End {
    x1: f64,
    v1: f64,
    u1: f64,
    u2: f64,
    switches: u64,
}

/// The exact map, as one would write it by hand: per sampling period, the velocity law picks
/// the spring (S = [1, 0] if ẋ1 ≥ 0: spring 1 on, x2 held; else spring 2 on, u1 held), the
/// payload's deviation from that spring's rest point turns by the 2×2 rotation of its free
/// oscillation, and the forced part y_p = F/(k − m ω²) sin(ω t) follows by phasor rotation.
fn exact_map(samples: u64, ts: f64) -> End {
    let w0 = (K / M1).sqrt();
    let (c, s) = ((w0 * ts).cos(), (w0 * ts).sin());
    let (cd, sd) = ((OMEGA * ts).cos(), (OMEGA * ts).sin());
    let a = F_HAT / (K - M1 * OMEGA * OMEGA);
    let (mut x1, mut v1, mut x2) = (0.0f64, 0.0f64, 0.0f64);
    // (sin ω t, cos ω t) at t = 0.
    let (mut sn, mut cs) = (0.0f64, 1.0f64);
    let mut spring1 = true;
    let mut u1 = 0.0;
    let mut switches = 0u64;
    for _ in 0..samples {
        let now1 = v1 >= 0.0;
        if now1 != spring1 {
            switches += 1;
            if now1 {
                x2 = x1 - u1; // spring 2 held u1: the connection point is where it is
            } else {
                u1 = x1 - x2; // spring 1 is held at its deformation
            }
            spring1 = now1;
        }
        let rest = if spring1 { x2 } else { u1 };
        // The free part about the rest point, rotated over T_s.
        let (y, v) = (x1 - rest - a * sn, v1 - a * OMEGA * cs);
        let (y, v) = (c * y + s / w0 * v, -w0 * s * y + c * v);
        (sn, cs) = (sn * cd + cs * sd, cs * cd - sn * sd);
        x1 = rest + y + a * sn;
        v1 = v + a * OMEGA * cs;
    }
    if spring1 {
        u1 = x1 - x2;
    } else {
        x2 = x1 - u1;
    }
    End {
        x1,
        v1,
        u1,
        u2: x2,
        switches,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// `fours run SCENE ARGS…` from the repository root: its wall time [s] and summary.
fn fours(args: &[&str]) -> (f64, String) {
    let t0 = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_fours"))
        .arg("run")
        .arg(SCENE)
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("the binary runs");
    let wall = t0.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (wall, String::from_utf8_lossy(&out.stdout).into_owned())
}

fn main() {
    let repeats: usize = std::env::var("PEERS_REPEATS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let ts = 2.0 * std::f64::consts::PI / 1000.0 / (K / M1).sqrt();
    let samples = (T_END / ts) as u64;
    println!(
        "Fig. 3.7, {samples} samples; {repeats} rounds; load {}",
        load_average()
    );
    // Round by round (the peer, then ours without and with recordings), so that a shared
    // host's drift falls on all three alike; each round's ratios are kept beside the medians.
    let dir = std::env::temp_dir().join(format!("fours-peers-{}", std::process::id()));
    let dir_arg = dir.to_string_lossy().into_owned();
    let (mut end, mut summary) = (None, String::new());
    let (mut peer, mut plain, mut recorded) = (vec![], vec![], vec![]);
    let (mut plain_ratio, mut recorded_ratio, mut recording) = (vec![], vec![], vec![]);
    for _ in 0..repeats {
        let t0 = Instant::now();
        end = Some(std::hint::black_box(exact_map(samples, ts)));
        let p = t0.elapsed().as_secs_f64();
        let (w, s) = fours(&["--no-record"]);
        summary = s;
        let r = fours(&["--out", &dir_arg]).0;
        peer.push(p);
        plain.push(w);
        recorded.push(r);
        plain_ratio.push(w / p);
        recorded_ratio.push(r / p);
        recording.push(100.0 * (r / w - 1.0));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let end = end.expect("ran");
    let (peer, plain, recorded) = (median(peer), median(plain), median(recorded));
    let (plain_ratio, recorded_ratio) = (median(plain_ratio), median(recorded_ratio));
    let recording = median(recording);
    println!("| what | fours | peer: hand-written exact map | ratio |");
    println!("|---|---|---|---|");
    println!(
        "| `fours run {SCENE} --no-record` (books on) | {plain:.3} s | {peer:.3} s | {:.2}× (a round's: {plain_ratio:.2}×) |",
        plain / peer
    );
    println!(
        "| the same with its recordings (.rrd, .mcap) | {recorded:.3} s | {peer:.3} s | {:.2}× (a round's: {recorded_ratio:.2}×; recording +{recording:.0} % of the run) |",
        recorded / peer,
    );
    println!(
        "medians of the rounds; a round's ratio: the median of the ratios within each round; load at the end {}",
        load_average()
    );
    let line = |key: &str| {
        summary
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_default()
            .to_string()
    };
    println!(
        "peer's end: x1 = {:.6e}, v1 = {:.6e}, u1 = {:.6e}, u2 = {:.6e}, {} switches",
        end.x1, end.v1, end.u1, end.u2, end.switches
    );
    println!(
        "fours' end: {}\n            {}",
        line("final"),
        line("switching")
    );
}
