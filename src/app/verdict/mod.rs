//! `evshadow report`: would an EV have done my driving? Recordings (or folders) become one
//! time-ordered history; every vehicle drives all of it (parking and charging between
//! recordings as the state machine does), and each local day is judged: covered by home
//! charging alone, needing public charging, or failed. Out come a verdict per vehicle, tables,
//! costs, CO₂ and charts, as self-contained HTML, Markdown or JSON, and optionally each
//! vehicle's telemetry as A Better Routeplanner CSV.
//!
//! Module map: `history` (decode, order), `simulate` (vehicles over the history),
//! `judge` (days, totals, sentence), `charges` (sessions in tariff slices), `tariff`,
//! `schedule` (drives placed on a calendar), `tz` (local days), `bands`, `reference`
//! (110 km/h), `render_md`, `render_json`, `render_html` + `charts`, `abrp`.

pub mod abrp;
pub mod bands;
pub mod charges;
pub mod charts;
pub mod history;
pub mod judge;
pub mod recording;
pub mod reference;
pub mod render_html;
pub mod render_json;
pub mod render_md;
pub mod schedule;
pub mod simulate;
pub mod tariff;
pub mod tz;

use std::collections::BTreeSet;
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use rayon::prelude::*;

use super::batch::collect_recordings;
use super::settings::{Settings, SimOptions};
use crate::ingest::decode::DecodeOptions;
use crate::sim::charger::{ChargerKind, ChargerSpec};
use crate::sim::engine::{EngineConfig, HistoryConfig};

use history::History;
use judge::{HomeInfo, PETROL_KG_CO2_PER_L, Pricing, Report, vehicle_verdict};
use recording::SAME_PLACE_M;
use schedule::Schedule;
use simulate::{EnRoute, SimPlan, simulate};
use tariff::Tariff;
use tz::LocalOffset;

/// Output format of `evshadow report`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ReportFormat {
    Html,
    Md,
    Json,
}

/// Home wallbox default (kW): single-phase 32 A at 230 V, the common home installation.
pub const DEFAULT_HOME_KW: f64 = 7.4;
/// Grid CO₂ intensity default (g/kWh): about the EU-27 average of recent years; set yours.
pub const DEFAULT_GRID_G_PER_KWH: f64 = 250.0;
/// The combustion car compared with (l/100 km of petrol): a typical compact car in real use.
pub const DEFAULT_ICE_L_PER_100KM: f64 = 6.5;

/// What `evshadow report` was asked for (the command line's `report` arguments).
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Recordings or folders of them, driven in time order as one history.
    pub recordings: Vec<PathBuf>,
    pub sim: SimOptions,
    /// Home charger power (kW, AC); 0: no home charging.
    pub home_kw: f64,
    /// Where home is (`None`: where the car spends its nights).
    pub home_at: Option<Place>,
    /// Prices file (`None`: no costs).
    pub tariff: Option<PathBuf>,
    /// Local time zone (`None`: the solar offset of the first position).
    pub tz: Option<LocalOffset>,
    /// Grid CO₂ intensity at the wall, g/kWh.
    pub grid_g_per_kwh: f64,
    /// Fuel use of the combustion car compared with, l/100 km.
    pub ice_l_per_100km: f64,
    /// When to charge at a public charger on the way.
    pub en_route: EnRoute,
    /// `None`: by the extension of `out`, else HTML.
    pub format: Option<ReportFormat>,
    pub out: Option<PathBuf>,
    /// Folder for each vehicle's ABRP telemetry CSV.
    pub abrp: Option<PathBuf>,
    pub accept_bad_checksum: bool,
}

impl std::str::FromStr for EnRoute {
    type Err = String;

    /// `BELOW,TO` in % (`--en-route 20,80`).
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || "expected BELOW,TO in %, e.g. 20,80".to_owned();
        let (a, b) = s.split_once(',').ok_or_else(bad)?;
        let below: f64 = a.trim().parse().map_err(|_| bad())?;
        let to: f64 = b.trim().parse().map_err(|_| bad())?;
        if !((0.0..=100.0).contains(&below) && (0.0..=100.0).contains(&to) && below < to) {
            return Err("need 0 ≤ BELOW < TO ≤ 100".to_owned());
        }
        Ok(EnRoute {
            below: below / 100.0,
            to: to / 100.0,
        })
    }
}

/// A place given as `LAT,LON` in degrees (`--home-at`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Place {
    pub lat_deg: f64,
    pub lon_deg: f64,
}

impl std::str::FromStr for Place {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || "expected LAT,LON in degrees, e.g. 48.25,11.65".to_owned();
        let (a, b) = s.split_once(',').ok_or_else(bad)?;
        let lat_deg: f64 = a.trim().parse().map_err(|_| bad())?;
        let lon_deg: f64 = b.trim().parse().map_err(|_| bad())?;
        if !((-90.0..=90.0).contains(&lat_deg) && (-180.0..=180.0).contains(&lon_deg)) {
            return Err("latitude within ±90°, longitude within ±180°".to_owned());
        }
        Ok(Place { lat_deg, lon_deg })
    }
}

/// Everything of a report run but the output.
pub struct ReportRun {
    pub report: Report,
    /// Per vehicle (file name, CSV text) when `--abrp` was given.
    pub abrp: Vec<(String, String)>,
}

/// Builds the report (no output written).
#[expect(
    clippy::too_many_lines,
    reason = "one list or layout that reads best in one place"
)]
pub fn build(args: &ReportOptions) -> anyhow::Result<ReportRun> {
    let en_route = args.en_route;
    anyhow::ensure!(
        args.home_kw.is_finite() && (0.0..=350.0).contains(&args.home_kw),
        "--home {}: must be between 0 (none) and 350 kW",
        args.home_kw
    );
    anyhow::ensure!(
        args.grid_g_per_kwh.is_finite() && (0.0..=2000.0).contains(&args.grid_g_per_kwh),
        "--grid-g-per-kwh {}: must be between 0 and 2000",
        args.grid_g_per_kwh
    );
    anyhow::ensure!(
        args.ice_l_per_100km.is_finite() && (0.0..=50.0).contains(&args.ice_l_per_100km),
        "--ice-l-per-100km {}: must be between 0 and 50",
        args.ice_l_per_100km
    );
    let tariff = args.tariff.as_deref().map(Tariff::read).transpose()?;
    // Without --vehicle/--vehicles: the bundled set (as every mode).
    let Settings {
        engine: base,
        setups,
        ..
    } = Settings::resolve(&args.sim)?;
    // Schedules (`.toml`) place drives on a calendar; every other input is a recording.
    let (schedule_paths, recording_args): (Vec<PathBuf>, Vec<PathBuf>) = args
        .recordings
        .iter()
        .cloned()
        .partition(|p| schedule::is_schedule(p));
    let schedules = schedule_paths
        .iter()
        .map(|p| Schedule::read(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let paths = collect_recordings(&recording_args)?;
    let decode = DecodeOptions {
        accept_bad_checksum_rmc: args.accept_bad_checksum,
    };
    let history: History =
        history::load(&paths, &schedules, &decode).map_err(anyhow::Error::msg)?;
    let inputs = paths.len() + schedules.iter().map(|s| s.drives.len()).sum::<usize>();
    for s in &history.skipped {
        tracing::warn!("{}: left out of the report: {}", s.path.display(), s.reason);
    }
    if history.recordings.is_empty() {
        let why = history
            .skipped
            .first()
            .map(|s| format!(" (first: {}: {})", s.path.display(), s.reason))
            .unwrap_or_default();
        anyhow::bail!("no usable recording among {inputs} input(s){why}");
    }
    let tz = args.tz.unwrap_or_else(|| {
        history
            .first_place()
            .map_or(LocalOffset::UTC, |p| LocalOffset::solar(p.1))
    });
    // Home: given, else the schedules' homes, else where the car spends its nights.
    let (home_places, place_from) = match &args.home_at {
        Some(p) => (vec![(p.lat_deg, p.lon_deg)], "given"),
        None if !history.homes.is_empty() => (history.homes.clone(), "schedule"),
        None => (
            history.overnight_place(tz).into_iter().collect(),
            "overnight",
        ),
    };
    let homes: Vec<ChargerSpec> = if args.home_kw > 0.0 {
        home_places
            .iter()
            .map(|&(lat, lon)| ChargerSpec {
                lat_deg: lat,
                lon_deg: lon,
                power_kw: args.home_kw,
                radius_m: SAME_PLACE_M,
                kind: Some(ChargerKind::Ac),
                name: Some("home".to_owned()),
            })
            .collect()
    } else {
        Vec::new()
    };
    let public = base.chargers.clone();
    let mut cfg = EngineConfig {
        history: HistoryConfig {
            enabled: false,
            ..HistoryConfig::default()
        },
        ..base
    };
    cfg.chargers.extend(homes.iter().cloned());
    let plan = SimPlan {
        cfg: &cfg,
        public: &public,
        en_route,
        tz,
        abrp: args.abrp.is_some(),
    };
    // One engine per thread, each with its share of the vehicles: the motion stream
    // (kinematics, altitude) is computed once per group, not once per vehicle.
    let group = setups
        .len()
        .div_ceil(rayon::current_num_threads().max(1))
        .max(1);
    let simulated: Vec<Vec<_>> = setups
        .par_chunks(group)
        .map(|g| simulate(&history, g, &plan))
        .collect();
    let references: Vec<f64> = setups
        .par_iter()
        .map(reference::reference_wh_per_km)
        .collect();
    let observed: Vec<_> = simulated.into_iter().flatten().zip(references).collect();
    let days: Vec<i64> = observed
        .iter()
        .flat_map(|(o, _)| o.days.keys().copied())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let pricing = Pricing {
        tariff,
        grid_g_per_kwh: args.grid_g_per_kwh,
        ice_l_per_100km: args.ice_l_per_100km,
        fuel_kg_co2_per_l: PETROL_KG_CO2_PER_L,
    };
    let vehicles = setups
        .iter()
        .zip(&observed)
        .map(|(s, (o, r))| vehicle_verdict(s, o, &days, tz, &homes, &pricing, *r))
        .collect();
    let abrp = if args.abrp.is_some() {
        setups
            .iter()
            .zip(&observed)
            .enumerate()
            .map(|(i, (s, (o, _)))| Ok((abrp::file_name(i, &s.name), abrp::csv(s, o)?)))
            .collect::<anyhow::Result<_>>()?
    } else {
        Vec::new()
    };
    let report = Report {
        days: days.len(),
        time_zone: tz.label(),
        recordings: history
            .recordings
            .iter()
            .map(|r| r.path.display().to_string())
            .collect(),
        skipped: history
            .skipped
            .iter()
            .map(|s| (s.path.display().to_string(), s.reason.clone()))
            .collect(),
        home: homes.first().map(|h| HomeInfo {
            lat_deg: h.lat_deg,
            lon_deg: h.lon_deg,
            power_kw: h.power_kw,
            place_from,
            more_places: homes[1..].iter().map(|h| (h.lat_deg, h.lon_deg)).collect(),
        }),
        public_chargers: public.len(),
        currency: pricing.tariff.as_ref().map(|t| t.currency.clone()),
        grid_g_per_kwh: pricing.grid_g_per_kwh,
        ice_l_per_100km: pricing.ice_l_per_100km,
        vehicles,
        units: crate::tui::format::Units::default(),
    };
    Ok(ReportRun { report, abrp })
}

/// The format: `--format`, else by the extension of `--out`, else HTML.
#[must_use]
pub fn format_of(args: &ReportOptions) -> ReportFormat {
    args.format.unwrap_or_else(|| {
        match args
            .out
            .as_deref()
            .and_then(|p| p.extension())
            .and_then(|e| e.to_str())
        {
            Some(e) if e.eq_ignore_ascii_case("md") => ReportFormat::Md,
            Some(e) if e.eq_ignore_ascii_case("json") => ReportFormat::Json,
            _ => ReportFormat::Html,
        }
    })
}

/// Renders a report in a format.
pub fn render(report: &Report, format: ReportFormat) -> anyhow::Result<String> {
    Ok(match format {
        ReportFormat::Html => render_html::html(report)?,
        ReportFormat::Md => render_md::markdown(report),
        ReportFormat::Json => render_json::json(report)?,
    })
}

/// `evshadow report`.
pub fn run_report(
    args: &ReportOptions,
    units: crate::tui::format::Units,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let mut run = build(args)?;
    run.report.units = units;
    let text = render(&run.report, format_of(args))?;
    if let Some(dir) = &args.abrp {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (name, csv) in &run.abrp {
            let p = dir.join(name);
            std::fs::write(&p, csv).with_context(|| format!("writing {}", p.display()))?;
        }
    }
    match &args.out {
        Some(p) => {
            std::fs::write(p, &text).with_context(|| format!("writing {}", p.display()))?;
            let r = &run.report;
            writeln!(
                out,
                "{} day(s), {} vehicle(s) → {}",
                r.days,
                r.vehicles.len(),
                p.display()
            )?;
            for v in &r.vehicles {
                writeln!(out, "{}: {}", v.name, v.verdict)?;
            }
        }
        None => out.write_all(text.as_bytes())?,
    }
    Ok(())
}
