//! The altitude estimator's figures (issue 11), every parameter measured the same way:
//!
//! 1. **Real drives** (`recordings/*.nmea`, and `../shared/recordings-real/` when present):
//!    modelled climb, descent and net change against the receiver's own GGA altitude through a
//!    running median (±120 s, computed here from the text, independently of the decoders), and
//!    what grade does to each vehicle's Wh/km (against the same run with grade off).
//! 2. **Synthetic receivers** on flat drive cycles (WLTC, NEDC, UDDS, HWFET, US06): Wh/km against
//!    the noiseless stream, every shipped vehicle, for σ 1–10 m, drift, spikes, 1 m steps.
//! 3. **Cold start** on UDDS (issue 11's receiver): net altitude change and Wh/km.
//! 4. **A true 5 % climb** (NEDC, σ 3 m + drift) and **hills** with GGA on 1 fix in 1/4/10:
//!    the climb's extra energy against `run_cycle` on the exact grade.
//!
//! `cargo run --release --example altitude_figures [-- --grade 'relax-m = 200'] [--only real,climbs]`
//! (the TOML of `[filter.grade]` overrides the defaults, for sweeps; `--only` picks tables of
//! `real`, `synthetic`, `cold`, `climbs`). The tables are in `docs/kinematics.md`.

#[allow(dead_code)] // reason: shared with the tests, which use other parts
#[path = "../tests/it/common/altitude_noise.rs"]
mod altitude_noise;
#[allow(dead_code)] // reason: shared with the tests, which use other parts
#[path = "../tests/it/common/fleet.rs"]
mod fleet;
#[allow(dead_code)] // reason: shared with the tests, which use other parts
#[path = "../tests/it/common/nmea_stream.rs"]
mod nmea_stream;
#[allow(dead_code)] // reason: shared with the tests, which use other parts
#[path = "../tests/it/common/repo.rs"]
mod repo;
#[allow(dead_code)] // reason: shared with the tests, which use other parts
#[path = "../tests/it/common/streams.rs"]
mod streams;

use std::path::{Path, PathBuf};

use altitude_noise::{Receiver, fixes, run, with_road};
use anyhow::Context;
use evshadow::app::cycles::{CYCLE_PAYLOAD_KG, run_cycle};
use evshadow::app::pipeline::Pipeline;
use evshadow::app::vehicles::LoadedVehicle;
use evshadow::ingest::decode::{DecodeOptions, Decoders};
use evshadow::ingest::source::file::open_input;
use evshadow::sim::engine::{Engine, RunSummary};
use evshadow::sim::kinematics::KinematicsConfig;
use fleet::{engine_config, setups_without_aux, shipped_vehicles, short_name};
use nmea_stream::{hills_grade, hills_m, shipped_cycle};

const CYCLES: [&str; 5] = ["wltc_class3b", "nedc", "udds", "hwfet", "us06"];

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut kin = KinematicsConfig::default();
    if let Some(i) = args.iter().position(|a| a == "--grade") {
        let text = args.get(i + 1).context("--grade needs a TOML text")?;
        kin.grade = toml::from_str(text).context("--grade")?;
    }
    // `--only real,synthetic,cold,climbs`: some of the tables (sweeps).
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1))
        .map(|s| s.split(',').map(str::to_owned).collect());
    let wanted = |name: &str| only.as_ref().is_none_or(|o| o.iter().any(|x| x == name));
    let vehicles = shipped_vehicles();
    if wanted("real") {
        real_drives(&kin, &vehicles)?;
    }
    if wanted("synthetic") {
        synthetic(&kin, &vehicles);
    }
    if wanted("cold") {
        cold_start(&kin, &vehicles);
    }
    if wanted("climbs") {
        climbs(&kin, &vehicles);
    }
    Ok(())
}

/// Climb, descent and net (m) of a running median (±120 s) of the GGA altitude of good fixes.
fn receiver_reference(text: &str) -> Option<(f64, f64, f64)> {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut day = 0.0;
    for line in text.lines() {
        let Some(i) = line.find("GGA,") else { continue };
        let f: Vec<&str> = line[i..].split(',').collect();
        if f.len() < 10 || !matches!(f[6], "1" | "2" | "4" | "5") {
            continue;
        }
        let (Some(tod), Ok(h)) = (parse_tod(f[1]), f[9].parse::<f64>()) else {
            continue;
        };
        let mut t = tod + day;
        if let Some(&(last, _)) = pts.last()
            && t < last - 43_200.0
        {
            day += 86_400.0;
            t += 86_400.0;
        }
        pts.push((t, h));
    }
    if pts.len() < 2 {
        return None;
    }
    let mut med = Vec::with_capacity(pts.len());
    let (mut lo, mut hi) = (0, 0);
    for &(t, _) in &pts {
        while pts[lo].0 < t - 120.0 {
            lo += 1;
        }
        while hi < pts.len() && pts[hi].0 <= t + 120.0 {
            hi += 1;
        }
        let mut w: Vec<f64> = pts[lo..hi].iter().map(|p| p.1).collect();
        w.sort_by(f64::total_cmp);
        med.push(w[w.len() / 2]);
    }
    let (mut up, mut down) = (0.0, 0.0);
    for w in med.windows(2) {
        let d = w[1] - w[0];
        if d > 0.0 {
            up += d;
        } else {
            down -= d;
        }
    }
    Some((up, down, med[med.len() - 1] - med[0]))
}

fn parse_tod(s: &str) -> Option<f64> {
    if s.len() < 6 {
        return None;
    }
    let h: f64 = s[0..2].parse().ok()?;
    let m: f64 = s[2..4].parse().ok()?;
    let sec: f64 = s[4..].parse().ok()?;
    Some(h * 3600.0 + m * 60.0 + sec)
}

fn replay(path: &Path, kin: &KinematicsConfig, vehicles: &[LoadedVehicle]) -> RunSummary {
    let opts = DecodeOptions {
        accept_bad_checksum_rmc: path.to_string_lossy().contains("span"),
    };
    let mut p = Pipeline::new(
        Decoders::with_options(opts),
        Engine::new(
            &engine_config(kin.clone()),
            setups_without_aux(vehicles, 75.0),
        ),
    );
    for f in open_input(path).expect("opens") {
        p.push(&f.expect("frame"));
    }
    p.finish();
    p.summary()
}

fn real_drives(kin: &KinematicsConfig, vehicles: &[LoadedVehicle]) -> anyhow::Result<()> {
    println!("## Real drives: modelled altitude vs the receiver's (running median ±120 s)\n");
    println!(
        "| drive | km | receiver climb / descent / net m | model climb / descent / net m | climb | source | Wh/km from grade (mean, min…max) |"
    );
    println!("|---|---:|---|---|---:|---|---|");
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo::path("recordings"))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "nmea"))
        .collect();
    files.sort();
    let flat = KinematicsConfig {
        grade: evshadow::sim::kinematics::GradeConfig {
            enabled: false,
            ..kin.grade.clone()
        },
        ..kin.clone()
    };
    for path in files {
        let text = String::from_utf8_lossy(&std::fs::read(&path)?).into_owned();
        let reference = receiver_reference(&text);
        let s = replay(&path, kin, vehicles);
        let s0 = replay(&path, &flat, vehicles);
        let src = &s.source;
        let deltas: Vec<f64> = s
            .vehicles
            .iter()
            .zip(&s0.vehicles)
            .map(|(a, b)| 100.0 * (a.energy_wh / b.energy_wh - 1.0))
            .collect();
        let (mean, min, max) = spread(&deltas);
        let (rc, rd, rn) = reference.unwrap_or((f64::NAN, f64::NAN, f64::NAN));
        println!(
            "| {} | {:.1} | {rc:.0} / {rd:.0} / {rn:+.0} | {:.0} / {:.0} / {:+.0} | {:+.1} % | {} | {mean:+.1} % ({min:+.1} … {max:+.1}) |",
            path.file_stem().unwrap_or_default().to_string_lossy(),
            src.distance_km,
            src.climb_m,
            src.descent_m,
            src.climb_m - src.descent_m,
            100.0 * (src.climb_m / rc - 1.0),
            src.altitude_source,
        );
    }
    println!();
    Ok(())
}

#[expect(
    clippy::cast_precision_loss,
    reason = "counts and indices far below 2^52 become f64"
)]
fn spread(v: &[f64]) -> (f64, f64, f64) {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, min, max)
}

/// Wh/km change of every vehicle against the noiseless stream, %.
fn against_noiseless(
    kin: &KinematicsConfig,
    vehicles: &[LoadedVehicle],
    cycle: &str,
    receiver: Receiver,
) -> (Vec<f64>, RunSummary) {
    let c = shipped_cycle(cycle);
    let flat = |_: f64| 400.0;
    let (exact, _) = run(&fixes(&c, &flat, Receiver::Exact, 1, 1), vehicles, kin);
    let (noisy, _) = run(&fixes(&c, &flat, receiver, 1, 2), vehicles, kin);
    let d = noisy
        .vehicles
        .iter()
        .zip(&exact.vehicles)
        .map(|(a, b)| 100.0 * (a.energy_wh / b.energy_wh - 1.0))
        .collect();
    (d, noisy)
}

fn synthetic(kin: &KinematicsConfig, vehicles: &[LoadedVehicle]) {
    println!("## Flat cycles, synthetic receiver noise: Wh/km vs the noiseless stream\n");
    println!(
        "| receiver | worst vehicle, per cycle ({}) | worst | climb m (worst cycle) |",
        CYCLES.join(", ")
    );
    println!("|---|---|---:|---:|");
    let receivers = [
        Receiver::White { sigma_m: 1.0 },
        Receiver::White { sigma_m: 3.0 },
        Receiver::White { sigma_m: 5.0 },
        Receiver::White { sigma_m: 10.0 },
        Receiver::Drift {
            sigma_m: 3.0,
            drift_m: 10.0,
        },
        Receiver::Drift {
            sigma_m: 3.0,
            drift_m: 30.0,
        },
        Receiver::Spikes { spike_m: 40.0 },
        Receiver::Quantised,
    ];
    for r in receivers {
        let mut cells = Vec::new();
        let (mut worst, mut climb) = (0.0f64, 0.0f64);
        for cycle in CYCLES {
            let (d, s) = against_noiseless(kin, vehicles, cycle, r);
            let w = d
                .iter()
                .copied()
                .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
            cells.push(format!("{w:+.1}"));
            if w.abs() > worst.abs() {
                worst = w;
                climb = s.source.climb_m;
            }
        }
        println!(
            "| {} | {} | {worst:+.1} % | {climb:.0} |",
            r.label(),
            cells.join(" / ")
        );
    }
    println!();
}

fn cold_start(kin: &KinematicsConfig, vehicles: &[LoadedVehicle]) {
    println!("## Cold start on UDDS (road flat at 500 m)\n");
    let (d, s) = against_noiseless(kin, vehicles, "udds", Receiver::ColdStart);
    let names: Vec<String> = vehicles.iter().map(short_name).collect();
    println!(
        "climb {:.0} m, descent {:.0} m, net {:+.0} m; Wh/km vs noiseless: {}\n",
        s.source.climb_m,
        s.source.descent_m,
        s.source.climb_m - s.source.descent_m,
        names
            .iter()
            .zip(&d)
            .map(|(n, x)| format!("{n} {x:+.1} %"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

#[expect(clippy::type_complexity, reason = "a table literal of tuples")]
fn climbs(kin: &KinematicsConfig, vehicles: &[LoadedVehicle]) {
    println!("## Climbs: extra energy of the road against run_cycle on the exact grade\n");
    println!("| case | per vehicle: stream / exact extra kWh → error |");
    println!("|---|---|");
    let nedc = shipped_cycle("nedc");
    let wltc = shipped_cycle("wltc_class3b");
    let flat_exact: Vec<f64> = vehicles
        .iter()
        .map(|v| run_cycle(&nedc, v, CYCLE_PAYLOAD_KG).energy_wh)
        .collect();
    let climb5 = |x: f64| 300.0 + 0.05 * x;
    let cases: Vec<(
        String,
        &dyn Fn(f64) -> f64,
        &dyn Fn(f64) -> f64,
        Receiver,
        usize,
    )> = vec![
        (
            "NEDC 5 %, σ 3 m + drift".into(),
            &climb5,
            &|_| 0.05,
            Receiver::Drift {
                sigma_m: 3.0,
                drift_m: 10.0,
            },
            1,
        ),
        (
            "NEDC 5 %, exact, GGA 1 in 4".into(),
            &climb5,
            &|_| 0.05,
            Receiver::Exact,
            4,
        ),
    ];
    for (name, road, grade, r, every) in cases {
        let (s, _) = run(&fixes(&nedc, road, r, every, 3), vehicles, kin);
        let (s0, _) = run(
            &fixes(&nedc, &|_| 300.0, Receiver::Exact, 1, 3),
            vehicles,
            kin,
        );
        let exact = with_road(&nedc, grade);
        let cells: Vec<String> = vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let want = run_cycle(&exact, v, CYCLE_PAYLOAD_KG).energy_wh - flat_exact[i];
                let got = s.vehicles[i].energy_wh - s0.vehicles[i].energy_wh;
                format!("{:+.1} %", 100.0 * (got / want - 1.0))
            })
            .collect();
        println!("| {name} | {} |", cells.join(", "));
    }
    for (cycle, every) in [(&wltc, 1usize), (&nedc, 1), (&wltc, 4), (&wltc, 10)] {
        let road = hills_m(400.0);
        let (s, _) = run(
            &fixes(cycle, &road, Receiver::Exact, every, 4),
            vehicles,
            kin,
        );
        let exact = with_road(cycle, &hills_grade);
        let cells: Vec<String> = vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let want = run_cycle(&exact, v, CYCLE_PAYLOAD_KG).consumption_wh_per_km;
                let got = s.vehicles[i].consumption_wh_per_km.unwrap_or(f64::NAN);
                format!("{:+.1} %", 100.0 * (got / want - 1.0))
            })
            .collect();
        println!(
            "| {} ±6 % hills, GGA 1 in {every} (Wh/km vs exact; climb {:.0} m) | {} |",
            cycle.name.split('_').next().unwrap_or("").to_uppercase(),
            s.source.climb_m,
            cells.join(", ")
        );
    }
    println!();
}
