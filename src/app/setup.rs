//! Builds the engine's configuration from what the user chose: vehicle files, payload,
//! battery and charging options, filters.

use std::path::PathBuf;

use anyhow::Context;

use super::cycles::{builtin_cycle, run_cycle};
use super::settings::RunConfigFile;
use super::sweep::{self, Sweep, Variant};
use super::vehicles::{LoadedVehicle, bundled_vehicles, load_vehicle, vehicle_files};
use crate::sim::charger::{ChargePolicy, ChargerSpec};
use crate::sim::cycle::DriveCycle;
use crate::sim::engine::AmbientConfig;
use crate::sim::engine::{EngineConfig, VehicleSetup};
use crate::sim::run::{HvacMode, RunConfig};
use crate::sim::thermal::cabin::DEFAULT_SET_POINT_C;

/// Live and replay default: a 75 kg driver (MODEL.md).
pub const DRIVER_KG: f64 = 75.0;

/// The options every simulating mode shares (replay, listen, connect, batch).
#[derive(Clone, Debug, clap::Args)]
pub struct SimOptions {
    /// Vehicle file(s): `--vehicle a.toml b.toml` or repeated (default: the bundled set).
    #[arg(long = "vehicle", num_args = 1.., value_name = "FILE")]
    pub vehicles: Vec<PathBuf>,
    /// Every vehicle file in a folder.
    #[arg(long = "vehicles", value_name = "DIR")]
    pub vehicles_dir: Option<PathBuf>,
    /// Payload on top of the curb mass.
    #[arg(long, default_value_t = DRIVER_KG, allow_negative_numbers = true)]
    pub payload_kg: f64,
    /// State of charge at the start, %.
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub soc_start: f64,
    /// Charging stops at this state of charge, %.
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    pub charge_target: f64,
    /// A charger: LAT,LON,POWER_KW[,RADIUS_M][,ac|dc] (repeatable; DC above 22 kW unless stated).
    #[arg(
        long = "charger",
        value_name = "LAT,LON,KW[,RADIUS_M][,ac|dc]",
        allow_hyphen_values = true
    )]
    pub chargers: Vec<String>,
    /// Charge at every stop longer than N minutes at P kW: `N,P` (e.g. `30,11`).
    #[arg(long = "charge-policy", value_name = "MIN,KW")]
    pub charge_policy: Option<String>,
    /// Heating level for every vehicle: 0 off, 1 low, 2 medium, 3 high.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    pub heating: u8,
    /// Air-conditioning level for every vehicle: 0 off, 1 low, 2 medium, 3 high.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=3))]
    pub cooling: u8,
    /// HVAC power: `logged` uses the heater and A/C power a drive log measured (the default
    /// when its columns exist), `model` the vehicle model's.
    #[arg(long, value_enum, value_name = "logged|model")]
    pub hvac: Option<HvacChoice>,
    /// Ambient temperature, °C. Turns on the weather model: air density, tyres, battery
    /// temperature and the climate model (heating/A-C levels become manual overrides).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "weather")]
    pub ambient_c: Option<f64>,
    /// Ambient temperature over time: a CSV with `time` (ISO 8601 or epoch seconds) and
    /// `temp_c` columns (hourly is enough).
    #[arg(long, value_name = "FILE")]
    pub weather: Option<PathBuf>,
    /// Cabin set-point of the climate model, °C.
    #[arg(long, default_value_t = DEFAULT_SET_POINT_C)]
    pub set_point_c: f64,
    /// Sweep a parameter of every vehicle: KEY=V1,V2,… or KEY=FROM:TO:STEP (repeatable; the
    /// configurations are the cartesian product). Keys: battery_kwh, payload_kg, curb_mass_kg,
    /// max_power_kw, drag_coefficient, frontal_area_m2, rolling_resistance_coefficient,
    /// recuperation_factor, aux_base_w.
    #[arg(long = "sweep", value_name = "KEY=VALUES")]
    pub sweep: Vec<String>,
    /// A TOML grid of sweep values (`battery_kwh = [40, 52, 64]` or
    /// `payload_kg = { from = 75, to = 475, step = 100 }`), combined with --sweep.
    #[arg(long = "sweep-file", value_name = "FILE")]
    pub sweep_file: Option<PathBuf>,
    /// Folder of SRTM `.hgt` terrain tiles (1″ or 3″, e.g. N46E007.hgt): where they cover the
    /// drive, grade comes from terrain elevation instead of GNSS altitude.
    #[arg(long, value_name = "DIR")]
    pub dem: Option<PathBuf>,
    /// Run config (TOML: [state], [[charger]], [charge-policy], [kinematics]); default:
    /// `$XDG_CONFIG_HOME/evshadow/config.toml` when it exists.
    #[arg(long, env = "EVSHADOW_CONFIG", hide_env_values = true)]
    pub config: Option<PathBuf>,
    /// The run config once read (one read however many vehicles).
    #[arg(skip)]
    pub loaded_config: std::sync::OnceLock<RunConfigFile>,
}

impl Default for SimOptions {
    /// The command line's defaults, with no vehicle yet.
    fn default() -> Self {
        SimOptions {
            vehicles: Vec::new(),
            vehicles_dir: None,
            payload_kg: DRIVER_KG,
            soc_start: 100.0,
            charge_target: 100.0,
            chargers: Vec::new(),
            charge_policy: None,
            heating: 0,
            dem: None,
            config: None,
            loaded_config: std::sync::OnceLock::new(),
            cooling: 0,
            hvac: None,
            sweep: Vec::new(),
            sweep_file: None,
            ambient_c: None,
            weather: None,
            set_point_c: DEFAULT_SET_POINT_C,
        }
    }
}

/// `--hvac` (the core's [`HvacMode`] stays free of the CLI crate).
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HvacChoice {
    Logged,
    Model,
}

impl SimOptions {
    /// The terrain tiles of `--dem`, if given (an unreadable or empty folder is an error).
    pub fn open_dem(&self) -> anyhow::Result<Option<crate::ingest::dem::Dem>> {
        self.dem
            .as_deref()
            .map(crate::ingest::dem::Dem::open)
            .transpose()
            .map_err(anyhow::Error::from)
    }

    /// The vehicle files named by `--vehicle` and `--vehicles DIR` (empty: none named).
    pub fn vehicle_paths(&self) -> anyhow::Result<Vec<PathBuf>> {
        named_vehicle_paths(&self.vehicles, self.vehicles_dir.as_deref())
    }

    /// The named vehicles loaded, or the bundled set when none are named.
    pub fn loaded_vehicles(&self) -> anyhow::Result<Vec<LoadedVehicle>> {
        load_named_or_bundled(&self.vehicles, self.vehicles_dir.as_deref())
    }

    /// The run config file (see [`RunConfigFile::load`]), read once.
    pub fn file_config(&self) -> anyhow::Result<&RunConfigFile> {
        if let Some(c) = self.loaded_config.get() {
            return Ok(c);
        }
        let c = RunConfigFile::load(self.config.as_deref())?;
        Ok(self.loaded_config.get_or_init(|| c))
    }

    pub fn engine_config(&self) -> anyhow::Result<EngineConfig> {
        let file = self.file_config()?;
        let mut chargers = file.charger.clone();
        for c in &self.chargers {
            chargers.push(ChargerSpec::parse_cli(c).with_context(|| format!("--charger {c}"))?);
        }
        Ok(EngineConfig {
            kinematics: file.kinematics.clone(),
            chargers,
            ambient: self.ambient()?,
            ..EngineConfig::default()
        })
    }

    /// `--ambient-c` or `--weather`, checked.
    pub fn ambient(&self) -> anyhow::Result<AmbientConfig> {
        if let Some(t) = self.ambient_c {
            check_ambient_c(t)?;
        }
        Ok(AmbientConfig {
            fixed_c: self.ambient_c,
            series: self
                .weather
                .as_deref()
                .map(super::weather::read_weather_csv)
                .transpose()?,
        })
    }

    pub fn run_config(&self, reference_wh_per_km: f64) -> anyhow::Result<RunConfig> {
        for (name, v) in [
            ("--soc-start", self.soc_start),
            ("--charge-target", self.charge_target),
        ] {
            anyhow::ensure!(
                v.is_finite() && (0.0..=100.0).contains(&v),
                "{name} {v}: must be between 0 and 100 %"
            );
        }
        anyhow::ensure!(
            self.payload_kg.is_finite() && (0.0..=5000.0).contains(&self.payload_kg),
            "--payload-kg {}: must be between 0 and 5000 kg",
            self.payload_kg
        );
        check_set_point_c(self.set_point_c)?;
        let mut run = RunConfig::new(reference_wh_per_km);
        run.set_point_c = self.set_point_c;
        run.soc_start = self.soc_start / 100.0;
        run.charge_target = self.charge_target / 100.0;
        run.heating_level = self.heating;
        run.cooling_level = self.cooling;
        run.hvac = match self.hvac {
            None | Some(HvacChoice::Logged) => HvacMode::Logged,
            Some(HvacChoice::Model) => HvacMode::Model,
        };
        let file = self.file_config()?;
        run.thresholds = file.state;
        run.policy = match &self.charge_policy {
            Some(p) => {
                Some(ChargePolicy::parse_cli(p).with_context(|| format!("--charge-policy {p}"))?)
            }
            None => file.charge_policy,
        };
        Ok(run)
    }

    /// The sweep of `--sweep` and `--sweep-file` (empty without either).
    pub fn sweep(&self) -> anyhow::Result<Sweep> {
        let cli = Sweep::parse_cli(&self.sweep).context("--sweep")?;
        match &self.sweep_file {
            Some(path) => Ok(cli.merge(Sweep::read_file(path)?)?),
            None => Ok(cli),
        }
    }

    /// Every vehicle at every sweep point (one each without a sweep), validated and named.
    pub fn variants(&self) -> anyhow::Result<Vec<Variant>> {
        let sweep = self.sweep()?;
        let loaded = self.loaded_vehicles()?;
        Ok(sweep::expand(&loaded, &sweep, self.payload_kg)?)
    }

    /// Loads every vehicle (at every sweep point) and prepares its setup.
    pub fn setups(&self) -> anyhow::Result<Vec<VehicleSetup>> {
        self.variants()?
            .iter()
            .map(|v| self.variant_setup(v))
            .collect()
    }

    pub fn setup(&self, v: &LoadedVehicle) -> anyhow::Result<VehicleSetup> {
        self.setup_with_payload(v, self.payload_kg)
    }

    /// The setup of one sweep configuration (its own name and payload).
    pub fn variant_setup(&self, v: &Variant) -> anyhow::Result<VehicleSetup> {
        let mut s = self.setup_with_payload(&v.vehicle, v.payload_kg)?;
        s.name.clone_from(&v.name);
        Ok(s)
    }

    fn setup_with_payload(
        &self,
        v: &LoadedVehicle,
        payload_kg: f64,
    ) -> anyhow::Result<VehicleSetup> {
        Ok(VehicleSetup {
            name: v.params.name.clone(),
            file: v.file.clone(),
            params: v.params.clone(),
            model: v.model(payload_kg),
            run: self.run_config(reference_consumption_wh_per_km(v, payload_kg))?,
        })
    }
}

/// `--vehicle` files then every file of `--vehicles DIR` (an empty folder is an error).
pub fn named_vehicle_paths(
    files: &[PathBuf],
    dir: Option<&std::path::Path>,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut paths = files.to_vec();
    if let Some(dir) = dir {
        paths.extend(vehicle_files(dir).with_context(|| format!("--vehicles {}", dir.display()))?);
    }
    Ok(paths)
}

/// The named vehicles loaded; none named: the bundled set compiled into the binary.
pub fn load_named_or_bundled(
    files: &[PathBuf],
    dir: Option<&std::path::Path>,
) -> anyhow::Result<Vec<LoadedVehicle>> {
    let paths = named_vehicle_paths(files, dir)?;
    if paths.is_empty() {
        return Ok(bundled_vehicles()?);
    }
    Ok(paths
        .iter()
        .map(|p| load_vehicle(p))
        .collect::<Result<_, _>>()?)
}

/// The vehicle's reference consumption for range estimates: WLTC at the battery with its base
/// auxiliary load (the range estimate blends the live consumption with it).
///
/// # Panics
/// Never: the bundled WLTC trace is parsed by a test.
#[must_use]
pub fn reference_consumption_wh_per_km(v: &LoadedVehicle, payload_kg: f64) -> f64 {
    // Parsed once: a sweep of thousands of configurations would otherwise parse it each time.
    static WLTC: std::sync::OnceLock<DriveCycle> = std::sync::OnceLock::new();
    let cycle = WLTC.get_or_init(|| {
        builtin_cycle("wltc")
            .and_then(Result::ok)
            .expect("the bundled WLTC parses (tested)")
    });
    let r = run_cycle(cycle, v, payload_kg);
    let base_aux_wh = v.params.auxiliaries.base_w * cycle.duration_s() / 3600.0;
    (r.energy_wh + base_aux_wh) / (cycle.distance_m() / 1000.0)
}

/// `--ambient-c`: a temperature cars are driven in.
pub fn check_ambient_c(t: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        t.is_finite() && (-50.0..=55.0).contains(&t),
        "--ambient-c {t}: must be between -50 and 55 °C"
    );
    Ok(())
}

/// `--set-point-c`: a cabin temperature people choose.
pub fn check_set_point_c(t: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        t.is_finite() && (10.0..=32.0).contains(&t),
        "--set-point-c {t}: must be between 10 and 32 °C"
    );
    Ok(())
}
