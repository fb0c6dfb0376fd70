//! One vehicle across a day: its model, battery, state machine, charging, range estimate,
//! events and summary. The engine owns the kinematics and drives one [`VehicleRun`] per
//! vehicle with the same motion.
//!
//! Choices (see also `state.rs`, `charger.rs`, `vehicle/charging.rs`, `range.rs`):
//! - **Time per state** is counted by intervals between transitions. Parked begins when the
//!   vehicle *started* standing (the dwell is parked time; the "PARKED" event carries that
//!   time), Driving begins when it started moving; a data gap is parked from its start.
//! - **Auxiliaries** draw power only while the car is on (Driving, Depleted): base load plus
//!   the heating and cooling levels, or instead of the levels the HVAC power a drive log
//!   measured ([`HvacMode::Logged`], the default when the data has it). Parked and Charging draw 0 W (pre-conditioning is out of
//!   scope). While Parked the model is stepped only for steps above the standing threshold
//!   (the car pulling out before the un-park dwell is up), with auxiliaries off.
//! - **Charging** happens only while standing; its supply is the charger at the place, else
//!   the policy's power, else (the user's key without either) the vehicle's own AC limit.
//!   A charge ends at the target SOC (→ Parked), by the key (→ Parked) or by driving off.
//! - **Depletion:** SOC never leaves [0, 1]. When the battery runs empty the state becomes
//!   Depleted (until a charge) at the interpolated kilometre and time; the energy still
//!   needed is counted in `energy_short_wh`.
//! - The hot path ([`VehicleRun::motion_step`] while driving) allocates nothing and formats
//!   nothing; events are stored as data and formatted in [`VehicleRun::drain_events`].

use serde::{Deserialize, Serialize};

use crate::sim::charger::{ChargePolicy, ChargerKind, ChargerSpec};
use crate::sim::motion::MotionInput;
use crate::sim::range::{RangeEstimator, RangeParams};
use crate::sim::snapshot::{Event, PowerBreakdown, VehicleSnapshot};
use crate::sim::state::{
    Manual, Reason, StateInputs, Thresholds, Transition, VehicleState, next, standing_after,
};
use crate::sim::thermal::VehicleThermal;
use crate::sim::thermal::cabin::DEFAULT_SET_POINT_C;
use crate::sim::time::Timestamp;
use crate::sim::vehicle::battery::Battery;
use crate::sim::vehicle::charging::{ChargingLimits, Supply};
use crate::sim::vehicle::model::{StepContext, Vehicle};
use crate::sim::vehicle::params::VehicleParams;

/// A parked car starts charging only when its SOC is this far below the target (fraction).
pub const CHARGE_RESTART_MARGIN: f64 = 0.02;

/// Below this distance the trip consumption (Wh/km) is not shown (m).
const MIN_CONSUMPTION_DISTANCE_M: f64 = 100.0;

/// Settings shared by every vehicle of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// SOC at the start (0..1), `--soc-start`, default 1.
    pub soc_start: f64,
    /// Charging stops here (0..1), `--charge-target`, default 1.
    pub charge_target: f64,
    pub thresholds: Thresholds,
    pub policy: Option<ChargePolicy>,
    /// The vehicle's reference consumption (battery side, Wh/km), e.g. from a WLTC run.
    pub reference_wh_per_km: f64,
    pub range: RangeParams,
    /// Initial auxiliary levels (0..=3: off, low, medium, high).
    pub heating_level: u8,
    pub cooling_level: u8,
    /// Whose HVAC power counts when the data logged one (`--hvac`).
    pub hvac: HvacMode,
    /// Cabin set-point of the climate model, °C (`--set-point-c`, default 21).
    pub set_point_c: f64,
}

/// Where the HVAC (cabin heating and air conditioning) power comes from.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HvacMode {
    /// The measured power when the data has it (drive logs with `heating_power_kw` /
    /// `aircon_power_kw`), else the model's: traction physics can then be judged on its own.
    #[default]
    Logged,
    /// The model's HVAC power, whatever the data logged.
    Model,
}

impl RunConfig {
    /// Defaults (SOC 100 %, target 100 %, default thresholds, no policy) for a vehicle with
    /// this reference consumption.
    #[must_use]
    pub fn new(reference_wh_per_km: f64) -> Self {
        RunConfig {
            soc_start: 1.0,
            charge_target: 1.0,
            thresholds: Thresholds::default(),
            policy: None,
            reference_wh_per_km,
            range: RangeParams::default(),
            heating_level: 0,
            cooling_level: 0,
            hvac: HvacMode::default(),
            set_point_c: DEFAULT_SET_POINT_C,
        }
    }
}

/// What the dashboard (or a script) tells a vehicle.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleCommand {
    /// Start charging here (standing only), or stop the current charge.
    ToggleCharging {
        now: Timestamp,
    },
    /// 0..=3 (off, low, medium, high); larger values are taken as 3.
    SetHeating(u8),
    SetCooling(u8),
}

/// One charging session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChargeStop {
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub start: Timestamp,
    pub duration_s: f64,
    /// Energy into the battery (Wh).
    pub energy_wh: f64,
    /// Energy from the wall (Wh).
    pub wall_wh: f64,
    /// The supply's rated power (kW) and kind.
    pub supply_kw: f64,
    pub kind: ChargerKind,
    /// Why it charged: `charger`, `policy` or `manual`.
    pub reason: Reason,
    pub soc_from: f64,
    pub soc_to: f64,
    /// A stop beside the recorded route ([`VehicleRun::charge_en_route`]): its minutes are
    /// added to the recorded timeline, not taken from a recorded stop.
    #[serde(default)]
    pub en_route: bool,
}

/// Where and when the battery ran empty.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Depletion {
    pub km: f64,
    pub time: Timestamp,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
}

/// The per-vehicle summary of a run (JSON). SOC values are fractions (0..1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleSummary {
    pub name: String,
    pub file: String,
    pub mass_kg: f64,
    /// Usable battery energy (Wh).
    pub battery_wh: f64,
    pub soc_start: f64,
    pub soc_end: f64,
    pub soc_min: f64,
    pub charge_target: f64,
    pub distance_km: f64,
    /// Net battery energy while driving: traction − regen + auxiliaries (Wh).
    pub energy_wh: f64,
    pub consumption_wh_per_km: Option<f64>,
    pub regen_wh: f64,
    pub aux_wh: f64,
    pub friction_brake_wh: f64,
    pub not_followed_s: f64,
    /// Battery-side energy charged (Wh), and what it took from the wall.
    pub charged_wh: f64,
    pub charged_wall_wh: f64,
    pub time_driving_s: f64,
    pub time_parked_s: f64,
    pub time_charging_s: f64,
    /// Time in Depleted (driving or standing on an empty battery).
    pub time_depleted_s: f64,
    pub charge_stops: Vec<ChargeStop>,
    /// `null` when the battery never ran empty.
    pub depleted_at_km: Option<f64>,
    pub depletion: Option<Depletion>,
    /// Energy needed beyond an empty battery (Wh).
    pub energy_short_wh: f64,
    /// Regeneration that did not fit into a full battery (Wh): with it the energy balance
    /// closes: (soc_start − soc_end)·battery = energy − charged − short + overflow.
    pub energy_overflow_wh: f64,
    pub reference_wh_per_km: f64,
    /// The range estimator's consumption at the end (Wh/km).
    pub consumption_estimate_wh_per_km: f64,
    /// With an ambient temperature (weather): its mean over the driving time (°C), the
    /// heating and air-conditioning energy (Wh, climate model or manual levels; also inside
    /// `aux_wh`), the cold battery's extra losses (Wh, inside `energy_wh`) and the pack
    /// temperature at the end (°C). Absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weather: Option<WeatherSummary>,
}

/// The weather part of a vehicle's summary (see [`VehicleSummary::weather`]).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeatherSummary {
    pub ambient_mean_c: f64,
    pub hvac_wh: f64,
    pub battery_thermal_loss_wh: f64,
    pub battery_end_c: f64,
    pub cabin_end_c: f64,
}

/// A charger at the current place, as this vehicle sees it.
#[derive(Copy, Clone, Debug, PartialEq)]
struct Here {
    supply: Supply,
    usable: bool,
}

#[derive(Copy, Clone, Debug, PartialEq)]
struct ActiveCharge {
    supply: Supply,
    reason: Reason,
    start: Timestamp,
    place: Option<(f64, f64)>,
    soc_from: f64,
    battery_wh: f64,
    wall_wh: f64,
    /// Power now (W): battery side and wall side.
    battery_w: f64,
    wall_w: f64,
}

#[derive(Copy, Clone, Debug, PartialEq)]
enum EventKind {
    Entered {
        state: VehicleState,
        from: VehicleState,
        reason: Reason,
        /// Charging: wall power at the start (W) and kind. Leaving charging: energy (Wh).
        power_w: f64,
        kind: ChargerKind,
        energy_wh: f64,
        soc: f64,
        km: f64,
    },
    NoDcHere {
        power_w: f64,
    },
    RefusedMoving,
    AlreadyAtTarget {
        soc: f64,
    },
}

#[derive(Copy, Clone, Debug, PartialEq)]
struct PendingEvent {
    time: Timestamp,
    place: Option<(f64, f64)>,
    kind: EventKind,
}

/// One vehicle on the stream (module doc).
#[derive(Clone, Debug)]
pub struct VehicleRun {
    name: String,
    file: String,
    vehicle: Vehicle,
    battery: Battery,
    charging: ChargingLimits,
    aux_base_w: f64,
    heating_levels_w: [f64; 4],
    cooling_levels_w: [f64; 4],
    heating_level: u8,
    cooling_level: u8,
    hvac_mode: HvacMode,
    /// The latest measured HVAC power (W) when the data logs it and the mode takes it: it
    /// replaces the heating and cooling levels.
    logged_hvac_w: Option<f64>,
    aux_on_w: f64,
    thresholds: Thresholds,
    policy: Option<ChargePolicy>,
    target_soc: f64,
    reference_wh_per_km: f64,
    thermal: VehicleThermal,
    /// Ambient temperature now (°C), when known.
    ambient_c: Option<f64>,
    /// Heating and A/C energy (Wh); ambient × driving time (°C·s) and driving time with an
    /// ambient (s), for the mean.
    hvac_wh: f64,
    ambient_c_s: f64,
    ambient_s: f64,

    state: VehicleState,
    since: Option<Timestamp>,
    now: Timestamp,
    time_in_s: [f64; 4],
    standing: bool,
    still_since: Timestamp,
    /// `still_since` + park dwell, and + the policy's minutes (cached for the fast path).
    park_due: Timestamp,
    policy_due: Option<Timestamp>,
    moving_since: Timestamp,
    moving_m: f64,
    manual: Manual,
    here: Option<Here>,
    place: Option<(f64, f64)>,
    warned_no_dc: bool,

    active: Option<ActiveCharge>,
    charge_done_at: Option<Timestamp>,
    stops: Vec<ChargeStop>,
    charged_wh: f64,
    charged_wall_wh: f64,

    range: RangeEstimator,
    soc_start: f64,
    soc_min: f64,
    /// Set by the step in which the battery ran empty: (time, km).
    empty_at: Option<(Timestamp, f64)>,
    depletion: Option<Depletion>,
    last_power: PowerBreakdown,
    events: Vec<PendingEvent>,
}

impl VehicleRun {
    #[must_use]
    pub fn new(
        name: String,
        file: String,
        params: &VehicleParams,
        vehicle: Vehicle,
        cfg: &RunConfig,
    ) -> Self {
        let battery = Battery::new(params.battery.usable_kwh * 1000.0, cfg.soc_start);
        let a = &params.auxiliaries;
        let mut run = VehicleRun {
            name,
            file,
            vehicle,
            soc_start: battery.soc(),
            soc_min: battery.soc(),
            battery,
            charging: ChargingLimits::new(&params.charging, &params.battery),
            aux_base_w: a.base_w,
            heating_levels_w: a.heating_levels_w,
            cooling_levels_w: a.cooling_levels_w,
            heating_level: cfg.heating_level.min(3),
            cooling_level: cfg.cooling_level.min(3),
            hvac_mode: cfg.hvac,
            logged_hvac_w: None,
            aux_on_w: 0.0,
            thresholds: cfg.thresholds,
            policy: cfg.policy,
            target_soc: cfg.charge_target.clamp(0.0, 1.0),
            reference_wh_per_km: cfg.reference_wh_per_km,
            thermal: VehicleThermal::new(params, cfg.set_point_c),
            ambient_c: None,
            hvac_wh: 0.0,
            ambient_c_s: 0.0,
            ambient_s: 0.0,
            state: VehicleState::Driving,
            since: None,
            now: Timestamp::ZERO,
            time_in_s: [0.0; 4],
            // Until the first data says otherwise (so the key works before any motion).
            standing: true,
            still_since: Timestamp::ZERO,
            park_due: Timestamp::ZERO,
            policy_due: None,
            moving_since: Timestamp::ZERO,
            moving_m: 0.0,
            manual: Manual::None,
            here: None,
            place: None,
            warned_no_dc: false,
            active: None,
            charge_done_at: None,
            stops: Vec::new(),
            charged_wh: 0.0,
            charged_wall_wh: 0.0,
            range: RangeEstimator::new(cfg.reference_wh_per_km, cfg.range),
            empty_at: None,
            depletion: None,
            last_power: PowerBreakdown::default(),
            events: Vec::with_capacity(8),
        };
        run.update_aux();
        run
    }

    fn update_aux(&mut self) {
        let hvac_w = self.logged_hvac_w.unwrap_or_else(|| {
            self.heating_levels_w[usize::from(self.heating_level)]
                + self.cooling_levels_w[usize::from(self.cooling_level)]
        });
        self.aux_on_w = self.aux_base_w + hvac_w;
    }

    /// The HVAC power the data measured (W, heating + air conditioning), held until the next
    /// value. Ignored with [`HvacMode::Model`]. Non-finite or negative values are ignored.
    pub fn set_logged_hvac(&mut self, power_w: f64) {
        if self.hvac_mode == HvacMode::Logged && power_w.is_finite() && power_w >= 0.0 {
            self.logged_hvac_w = Some(power_w);
            self.update_aux();
        }
    }

    /// True once a measured HVAC power replaced the model's.
    #[must_use]
    pub fn hvac_logged(&self) -> bool {
        self.logged_hvac_w.is_some()
    }

    /// The first time the run sees starts the clock.
    fn begin(&mut self, t: Timestamp) {
        if self.since.is_none() {
            self.since = Some(t);
            self.now = t;
            self.set_still_since(t);
            self.moving_since = t;
        }
    }

    fn set_still_since(&mut self, t: Timestamp) {
        self.still_since = t;
        self.park_due = t.plus_secs(self.thresholds.park_dwell_s);
        self.policy_due = self.policy.map(|p| t.plus_secs(p.min_stop_min * 60.0));
    }

    fn set_here(&mut self, here: Option<&ChargerSpec>) {
        self.here = here.map(|c| {
            let supply = Supply {
                power_w: c.power_kw * 1000.0,
                kind: c.kind(),
            };
            Here {
                supply,
                usable: self.charging.wall_limit_w(supply) > 0.0,
            }
        });
    }

    /// One motion step (possibly at standstill). `here`: the charger at the current place
    /// (`charger::find`), `place`: current lat/lon if known.
    pub fn motion_step(
        &mut self,
        step: &StepContext,
        m: &MotionInput,
        here: Option<&ChargerSpec>,
        place: Option<(f64, f64)>,
    ) {
        // NaN or non-positive steps are skipped (the engine counts them).
        if m.dt_s.is_nan() || m.dt_s <= 0.0 {
            return;
        }
        let t1 = m.time;
        // The step's start, computed only where it is needed: its rounding is a libm call,
        // and this runs for every vehicle on every step.
        let t0 = || t1.plus_secs(-m.dt_s);
        if self.since.is_none() {
            self.begin(t0());
        }
        self.set_here(here);
        if place.is_some() {
            self.place = place;
        }
        let standing = standing_after(self.standing, m.speed_mps, &self.thresholds);
        if standing != self.standing {
            if standing {
                self.set_still_since(t0());
            } else {
                self.moving_since = t0();
                self.moving_m = 0.0;
            }
            self.standing = standing;
        }
        if !standing {
            self.moving_m += m.distance_m;
        }

        match self.state {
            VehicleState::Driving | VehicleState::Depleted => self.drive(step, m, true),
            VehicleState::Parked | VehicleState::Charging => {
                if standing {
                    self.last_power = PowerBreakdown::default();
                    if self.state == VehicleState::Charging && t1 > self.now {
                        self.charge_until(t1);
                    } else {
                        self.stand(m.dt_s);
                    }
                } else {
                    // Pulling out: the motion is real, the car is not yet "on".
                    self.drive(step, m, false);
                }
            }
        }
        if t1 > self.now {
            self.now = t1;
        }
        if self.quiet() {
            return;
        }
        self.evaluate(self.now, false);
    }

    /// Fast path: true when no transition is possible now (checked without building the
    /// machine's inputs). Moving, or standing shorter than the park dwell, with no key.
    #[inline]
    fn quiet(&self) -> bool {
        let waiting = !self.standing || (self.now < self.park_due && self.manual == Manual::None);
        match self.state {
            VehicleState::Driving => waiting && !self.battery.is_empty(),
            VehicleState::Depleted => waiting,
            VehicleState::Parked => {
                self.standing
                    && self.manual == Manual::None
                    && self.here.is_none()
                    && self.policy_due.is_none_or(|t| self.now < t)
            }
            VehicleState::Charging => false,
        }
    }

    /// The heating and air-conditioning power of the manual levels, if any is set (W).
    fn manual_hvac_w(&self) -> Option<f64> {
        (self.heating_level > 0 || self.cooling_level > 0).then(|| {
            self.heating_levels_w[usize::from(self.heating_level)]
                + self.cooling_levels_w[usize::from(self.cooling_level)]
        })
    }

    /// The ambient temperature from now on (°C), `None` when unknown.
    pub fn set_ambient(&mut self, ambient_c: Option<f64>) {
        self.ambient_c = ambient_c;
    }

    /// Standing with the car off for `dt_s`: cabin and pack drift towards ambient.
    fn stand(&mut self, dt_s: f64) {
        if let Some(a) = self.ambient_c {
            self.thermal.stand(a, dt_s, 0.0);
        }
    }

    /// The model step and the battery (`on`: the car is on, auxiliaries run); records where
    /// the battery ran empty.
    #[inline]
    fn drive(&mut self, step: &StepContext, m: &MotionInput, on: bool) {
        let distance_before_m = self.vehicle.counters.distance_m;
        let energy_before_wh = self.battery.energy_wh;
        let e_wh = match self.ambient_c {
            None => {
                let aux_w = if on { self.aux_on_w } else { 0.0 };
                if on && let Some(w) = self.logged_hvac_w.or_else(|| self.manual_hvac_w()) {
                    self.hvac_wh += w * step.dt_s / 3600.0;
                }
                self.vehicle.step(step, aux_w)
            }
            Some(a) => {
                let (base_w, hvac) = if on {
                    // Measured power (HvacMode::Logged) or manual levels override the model.
                    (
                        self.aux_base_w,
                        self.logged_hvac_w.or_else(|| self.manual_hvac_w()),
                    )
                } else {
                    (0.0, Some(0.0))
                };
                let r = self.thermal.drive(&mut self.vehicle, step, a, base_w, hvac);
                self.hvac_wh += r.hvac_w * step.dt_s / 3600.0;
                self.ambient_c_s += a * step.dt_s;
                self.ambient_s += step.dt_s;
                r.battery_wh
            }
        };
        self.last_power = self.vehicle.last;
        let short = self.battery.apply(e_wh);
        self.range.add(e_wh, step.distance_m);
        let soc = self.battery.soc();
        if soc < self.soc_min {
            self.soc_min = soc;
        }
        if short > 0.0 && self.empty_at.is_none() && self.state != VehicleState::Depleted {
            // The share of the step the battery still covered.
            let f = if e_wh > 0.0 {
                (energy_before_wh / e_wh).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = m.time.plus_secs(-m.dt_s);
            self.empty_at = Some((
                t0.plus_secs(f * step.dt_s),
                (distance_before_m + f * step.distance_m) / 1000.0,
            ));
        }
    }

    /// A stretch of time with no motion data (a gap in the stream, or the stream stopped):
    /// parked from `from` (from when the vehicle started standing, if it already stood), and
    /// charging if the rules say so, up to `to`.
    pub fn idle(
        &mut self,
        from: Timestamp,
        to: Timestamp,
        here: Option<&ChargerSpec>,
        place: Option<(f64, f64)>,
    ) {
        self.begin(from);
        let from = from.max(self.now);
        if to <= from {
            return;
        }
        self.set_here(here);
        if place.is_some() {
            self.place = place;
        }
        if !self.standing {
            self.standing = true;
            self.set_still_since(from);
        }
        self.now = from;
        self.evaluate(from, true);
        self.advance(to, true);
    }

    /// Time passes with no data (a tick while the phone is silent): dwell timers and
    /// charging advance up to `now`; the standing/moving classification stays as the last
    /// data left it. `here: None` keeps the charger known from the last step.
    pub fn tick(&mut self, now: Timestamp, here: Option<&ChargerSpec>) {
        self.begin(now);
        if now <= self.now {
            return;
        }
        if here.is_some() {
            self.set_here(here);
        }
        self.advance(now, false);
    }

    pub fn command(&mut self, c: VehicleCommand) {
        match c {
            VehicleCommand::SetHeating(l) => {
                self.heating_level = l.min(3);
                self.update_aux();
            }
            VehicleCommand::SetCooling(l) => {
                self.cooling_level = l.min(3);
                self.update_aux();
            }
            VehicleCommand::ToggleCharging { now } => {
                self.begin(now);
                if now > self.now {
                    self.advance(now, false);
                }
                let t = self.now;
                if self.state == VehicleState::Charging {
                    self.manual = Manual::Stop;
                } else if !self.standing {
                    self.push_event(t, EventKind::RefusedMoving);
                    return;
                } else {
                    let supply = self.manual_supply();
                    if self
                        .charging
                        .finished(supply, &self.battery, self.target_soc)
                    {
                        self.push_event(
                            t,
                            EventKind::AlreadyAtTarget {
                                soc: self.battery.soc(),
                            },
                        );
                        return;
                    }
                    self.manual = Manual::Start;
                }
                self.evaluate(t, false);
            }
        }
    }

    /// A charge at a charger beside the recorded route, taken at once: the battery gets what
    /// `supply` delivers from the current SOC up to `to_soc`, and the stop's duration is the
    /// time that would take. The recorded timeline does not move (the minutes are *added* to
    /// the day); the state stays Driving. Only while driving and below `to_soc`; a vehicle
    /// that cannot use the supply (DC without DC charging) gets nothing. Returns the stop.
    pub fn charge_en_route(&mut self, supply: Supply, to_soc: f64) -> Option<&ChargeStop> {
        if self.state != VehicleState::Driving
            || self.charging.wall_limit_w(supply) <= 0.0
            || self.charging.finished(supply, &self.battery, to_soc)
        {
            return None;
        }
        let soc_from = self.battery.soc();
        // A day is the longest stop one could want; the curve ends the charge long before.
        let r = self.charging.charge(
            &mut self.battery,
            supply,
            to_soc.min(self.target_soc),
            86_400.0,
        );
        self.charged_wh += r.battery_wh;
        self.charged_wall_wh += r.wall_wh;
        self.stops.push(ChargeStop {
            lat_deg: self.place.map(|p| p.0),
            lon_deg: self.place.map(|p| p.1),
            start: self.now,
            duration_s: r.elapsed_s,
            energy_wh: r.battery_wh,
            wall_wh: r.wall_wh,
            supply_kw: supply.power_w / 1000.0,
            kind: supply.kind,
            reason: Reason::Charger,
            soc_from,
            soc_to: self.battery.soc(),
            en_route: true,
        });
        self.stops.last()
    }

    /// The supply of a manual charge: the charger here, else the policy, else the vehicle's
    /// own AC limit (a wallbox that matches the car).
    fn manual_supply(&self) -> Supply {
        match (self.here, self.policy) {
            (Some(h), _) if h.usable => h.supply,
            (_, Some(p)) => Supply {
                power_w: p.power_kw * 1000.0,
                kind: p.kind(),
            },
            _ => Supply {
                power_w: self.charging.ac_max_w,
                kind: ChargerKind::Ac,
            },
        }
    }

    fn policy_supply(&self) -> Option<Supply> {
        self.policy.map(|p| Supply {
            power_w: p.power_kw * 1000.0,
            kind: p.kind(),
        })
    }

    /// The supply a charge would use now (for the target check), if any.
    fn candidate_supply(&self) -> Option<Supply> {
        if let Some(a) = self.active {
            return Some(a.supply);
        }
        if self.manual == Manual::Start {
            return Some(self.manual_supply());
        }
        match self.here {
            Some(h) if h.usable => Some(h.supply),
            _ => self.policy_supply(),
        }
    }

    fn inputs(&self, t: Timestamp, no_data: bool) -> StateInputs {
        let standing = self.standing || no_data;
        let mut i = StateInputs {
            standing,
            standing_s: if standing {
                t.seconds_since(self.still_since)
            } else {
                0.0
            },
            moving_s: if standing {
                0.0
            } else {
                t.seconds_since(self.moving_since)
            },
            moving_m: if standing { 0.0 } else { self.moving_m },
            no_data,
            manual: self.manual,
            empty: self.battery.is_empty(),
            ..StateInputs::default()
        };
        if self.state != VehicleState::Driving {
            i.charger_here = self.here.is_some_and(|h| h.usable);
            i.policy_after_s = self.policy.map(|p| p.min_stop_min * 60.0);
            // A parked car (re)starts charging only below the target by a margin, as cars and
            // chargers do: otherwise a car that reached its target and drives off from the
            // charger would log a zero-length "charge" for the few Wh its first metres cost.
            let start_below = if self.state == VehicleState::Charging {
                0.0
            } else {
                CHARGE_RESTART_MARGIN
            };
            i.at_target = match self.candidate_supply() {
                Some(s) => self
                    .charging
                    .finished(s, &self.battery, self.target_soc - start_below),
                None => self.battery.soc() >= self.target_soc - start_below,
            };
        }
        i
    }

    /// Applies transitions at `t` until the machine stays.
    fn evaluate(&mut self, t: Timestamp, no_data: bool) {
        for _ in 0..4 {
            let i = self.inputs(t, no_data);
            match next(self.state, &i, &self.thresholds) {
                Transition::Stay => break,
                Transition::To(s, r) => self.transition(s, r, t),
            }
        }
        if !self.warned_no_dc
            && matches!(self.state, VehicleState::Parked | VehicleState::Depleted)
            && self.standing
            && let Some(h) = self.here
            && !h.usable
        {
            self.warned_no_dc = true;
            self.push_event(
                t,
                EventKind::NoDcHere {
                    power_w: h.supply.power_w,
                },
            );
        }
    }

    fn transition(&mut self, to: VehicleState, reason: Reason, t: Timestamp) {
        let since = self.since.unwrap_or(t);
        let at = match (to, reason) {
            (VehicleState::Parked, Reason::Dwell | Reason::NoData)
                if self.state == VehicleState::Driving =>
            {
                self.still_since
            }
            (VehicleState::Driving, Reason::Moved) => self.moving_since,
            (VehicleState::Depleted, _) => self.empty_at.map_or(t, |(et, _)| et),
            (VehicleState::Parked, Reason::TargetReached) => self.charge_done_at.unwrap_or(t),
            _ => t,
        }
        .max(since)
        .min(t);
        self.time_in_s[self.state.index()] += at.seconds_since(since);
        let from = self.state;
        let mut energy_wh = 0.0;
        let mut power_w = 0.0;
        let mut kind = ChargerKind::Ac;
        if from == VehicleState::Charging
            && let Some(a) = self.active.take()
        {
            energy_wh = a.battery_wh;
            self.stops.push(ChargeStop {
                lat_deg: a.place.map(|p| p.0),
                lon_deg: a.place.map(|p| p.1),
                start: a.start,
                duration_s: at.seconds_since(a.start),
                energy_wh: a.battery_wh,
                wall_wh: a.wall_wh,
                supply_kw: a.supply.power_w / 1000.0,
                kind: a.supply.kind,
                reason: a.reason,
                soc_from: a.soc_from,
                soc_to: self.battery.soc(),
                en_route: false,
            });
        }
        self.charge_done_at = None;
        match to {
            VehicleState::Driving => {
                self.manual = Manual::None;
                self.warned_no_dc = false;
            }
            VehicleState::Charging => {
                let supply = match reason {
                    Reason::Charger => self.here.map_or_else(|| self.manual_supply(), |h| h.supply),
                    Reason::Policy => self.policy_supply().unwrap_or_else(|| self.manual_supply()),
                    _ => self.manual_supply(),
                };
                let soc = self.battery.soc();
                let battery_w = self.charging.battery_power_w(supply, soc);
                power_w = self.charging.wall_limit_w(supply);
                kind = supply.kind;
                self.active = Some(ActiveCharge {
                    supply,
                    reason,
                    start: at,
                    place: self.place,
                    soc_from: soc,
                    battery_wh: 0.0,
                    wall_wh: 0.0,
                    battery_w,
                    wall_w: battery_w / self.charging.efficiency,
                });
                self.last_power = PowerBreakdown {
                    battery_w: -battery_w,
                    ..PowerBreakdown::default()
                };
            }
            VehicleState::Parked => {
                self.last_power = PowerBreakdown::default();
                if reason == Reason::TargetReached {
                    self.manual = Manual::None;
                }
            }
            VehicleState::Depleted => {}
        }
        let km = match (to, self.empty_at) {
            (VehicleState::Depleted, Some((_, km))) => km,
            _ => self.vehicle.counters.distance_m / 1000.0,
        };
        if to == VehicleState::Depleted {
            if self.depletion.is_none() {
                self.depletion = Some(Depletion {
                    km,
                    time: at,
                    lat_deg: self.place.map(|p| p.0),
                    lon_deg: self.place.map(|p| p.1),
                });
            }
            self.empty_at = None;
        }
        if from == VehicleState::Depleted {
            self.empty_at = None;
        }
        self.state = to;
        self.since = Some(at);
        self.push_event(
            at,
            EventKind::Entered {
                state: to,
                from,
                reason,
                power_w,
                kind,
                energy_wh,
                soc: self.battery.soc(),
                km,
            },
        );
    }

    fn push_event(&mut self, time: Timestamp, kind: EventKind) {
        self.events.push(PendingEvent {
            time,
            place: self.place,
            kind,
        });
    }

    /// The next instant (after `self.now`) at which a timer can change the state.
    fn next_timer(&self, no_data: bool) -> Option<Timestamp> {
        if !(self.standing || no_data) {
            return None;
        }
        let (dwell, policy) = (self.park_due, self.policy_due);
        let t = match self.state {
            VehicleState::Driving => Some(dwell),
            VehicleState::Parked => policy,
            VehicleState::Depleted => Some(match policy {
                Some(p) => p.max(dwell),
                None => dwell,
            }),
            VehicleState::Charging => None,
        };
        t.filter(|&t| t > self.now)
    }

    /// Advances time with no motion to `to`: charging, and transitions when timers expire.
    fn advance(&mut self, to: Timestamp, no_data: bool) {
        // Each pass ends at a timer, a finished charge or `to`; a handful of passes suffice.
        for _ in 0..16 {
            if self.now >= to {
                break;
            }
            let mut t = self.next_timer(no_data).map_or(to, |x| x.min(to));
            if self.state == VehicleState::Charging && (self.standing || no_data) {
                if let Some(done) = self.charge_until(t) {
                    t = done;
                }
            } else {
                self.stand(t.seconds_since(self.now));
            }
            self.now = t;
            self.evaluate(t, no_data);
        }
        if self.now < to {
            self.now = to;
        }
    }

    /// Charges from `self.now` to `t`; returns the instant the charge finished, if it did.
    fn charge_until(&mut self, t: Timestamp) -> Option<Timestamp> {
        let a = self.active.as_mut()?;
        let dt_s = t.seconds_since(self.now);
        if dt_s <= 0.0 {
            return None;
        }
        // A cold pack accepts less (sim::thermal::battery); the charge's losses warm it.
        self.charging.acceptance = self.thermal.acceptance();
        let r = self
            .charging
            .charge(&mut self.battery, a.supply, self.target_soc, dt_s);
        if let Some(amb) = self.ambient_c {
            self.thermal
                .stand(amb, dt_s, -r.battery_wh * 3600.0 / r.elapsed_s.max(1e-9));
            if r.elapsed_s < dt_s {
                self.thermal.stand(amb, dt_s - r.elapsed_s, 0.0);
            }
        }
        a.battery_wh += r.battery_wh;
        a.wall_wh += r.wall_wh;
        self.charged_wh += r.battery_wh;
        self.charged_wall_wh += r.wall_wh;
        let soc = self.battery.soc();
        a.battery_w = if r.done {
            0.0
        } else {
            self.charging.battery_power_w(a.supply, soc)
        };
        a.wall_w = a.battery_w / self.charging.efficiency;
        self.last_power = PowerBreakdown {
            battery_w: -a.battery_w,
            ..PowerBreakdown::default()
        };
        if r.done {
            let done = self.now.plus_secs(r.elapsed_s).min(t);
            self.charge_done_at = Some(done);
            Some(done)
        } else {
            None
        }
    }

    #[must_use]
    pub fn state(&self) -> VehicleState {
        self.state
    }

    #[must_use]
    pub fn battery(&self) -> &Battery {
        &self.battery
    }

    #[must_use]
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Remaining range (km) and range at 100 % (km) by the estimator.
    #[must_use]
    pub fn range_km(&self) -> (f64, f64) {
        (
            self.range.range_km(self.battery.energy_wh),
            self.range.range_km(self.battery.usable_wh),
        )
    }

    pub fn fill_snapshot(&self, out: &mut VehicleSnapshot) {
        out.name.clone_from(&self.name);
        out.file.clone_from(&self.file);
        out.state = self.state;
        out.state_since = self.since;
        out.state_duration_s = self.since.map_or(0.0, |s| self.now.seconds_since(s));
        let (battery_w, wall_w) = self.active.map_or((0.0, 0.0), |a| (a.battery_w, a.wall_w));
        out.charging_power_w = battery_w;
        out.charging_wall_w = wall_w;
        out.power = self.last_power;
        out.soc = self.battery.soc();
        let (range, full) = self.range_km();
        out.range_km = range;
        out.range_full_km = full;
        out.battery_wh = self.battery.usable_wh;
        out.energy_left_wh = self.battery.energy_wh;
        let c = &self.vehicle.counters;
        out.distance_km = c.distance_m / 1000.0;
        out.energy_wh = c.battery_net_wh();
        out.consumption_wh_per_km = consumption(c.battery_net_wh(), c.distance_m);
        out.consumption_estimate_wh_per_km = self.range.consumption_wh_per_km();
        out.charge_stops = (self.stops.len() + usize::from(self.active.is_some())) as u32;
        out.charged_wh = self.charged_wh;
        out.energy_short_wh = self.battery.short_wh;
        out.depleted_at_km = self.depletion.map(|d| d.km);
        out.heating_level = self.heating_level;
        out.cooling_level = self.cooling_level;
        out.not_followed_s = c.not_followed_s;
        let temps = self.thermal.temperatures_c();
        out.cabin_c = temps.map(|t| t.0);
        out.battery_c = temps.map(|t| t.1);
    }

    /// Moves the events since the last call to `out`, tagged with `vehicle` (the index into
    /// `Snapshot::vehicles`).
    pub fn drain_events(&mut self, vehicle: usize, out: &mut Vec<Event>) {
        for e in self.events.drain(..) {
            let (state, message) = match e.kind {
                EventKind::Entered {
                    state,
                    from,
                    reason,
                    power_w,
                    kind,
                    energy_wh,
                    soc,
                    km,
                } => (
                    Some(state),
                    entered_message(state, from, reason, power_w, kind, energy_wh, soc, km),
                ),
                EventKind::NoDcHere { power_w } => (
                    None,
                    format!(
                        "DC charger here ({:.0} kW): this vehicle has no DC charging",
                        power_w / 1000.0
                    ),
                ),
                EventKind::RefusedMoving => {
                    (None, "CHARGING refused: the vehicle is moving".to_owned())
                }
                EventKind::AlreadyAtTarget { soc } => (
                    None,
                    format!(
                        "CHARGING not needed: SOC {:.0} % is at the target",
                        soc * 100.0
                    ),
                ),
            };
            out.push(Event {
                time: e.time,
                vehicle: Some(vehicle),
                message,
                state,
                lat_deg: e.place.map(|p| p.0),
                lon_deg: e.place.map(|p| p.1),
            });
        }
    }

    #[must_use]
    pub fn summary(&self) -> VehicleSummary {
        let mut time_in_s = self.time_in_s;
        if let Some(s) = self.since {
            time_in_s[self.state.index()] += self.now.seconds_since(s);
        }
        let mut stops = self.stops.clone();
        if let Some(a) = self.active {
            stops.push(ChargeStop {
                lat_deg: a.place.map(|p| p.0),
                lon_deg: a.place.map(|p| p.1),
                start: a.start,
                duration_s: self.now.seconds_since(a.start),
                energy_wh: a.battery_wh,
                wall_wh: a.wall_wh,
                supply_kw: a.supply.power_w / 1000.0,
                kind: a.supply.kind,
                reason: a.reason,
                soc_from: a.soc_from,
                soc_to: self.battery.soc(),
                en_route: false,
            });
        }
        let c = &self.vehicle.counters;
        VehicleSummary {
            name: self.name.clone(),
            file: self.file.clone(),
            mass_kg: self.vehicle.model.mass_kg,
            battery_wh: self.battery.usable_wh,
            soc_start: self.soc_start,
            soc_end: self.battery.soc(),
            soc_min: self.soc_min,
            charge_target: self.target_soc,
            distance_km: c.distance_m / 1000.0,
            energy_wh: c.battery_net_wh(),
            consumption_wh_per_km: consumption(c.battery_net_wh(), c.distance_m),
            regen_wh: c.regen_wh,
            aux_wh: c.aux_wh,
            friction_brake_wh: c.friction_brake_wh,
            not_followed_s: c.not_followed_s,
            charged_wh: self.charged_wh,
            charged_wall_wh: self.charged_wall_wh,
            time_driving_s: time_in_s[VehicleState::Driving.index()],
            time_parked_s: time_in_s[VehicleState::Parked.index()],
            time_charging_s: time_in_s[VehicleState::Charging.index()],
            time_depleted_s: time_in_s[VehicleState::Depleted.index()],
            charge_stops: stops,
            depleted_at_km: self.depletion.map(|d| d.km),
            depletion: self.depletion,
            energy_short_wh: self.battery.short_wh,
            energy_overflow_wh: self.battery.overflow_wh,
            reference_wh_per_km: self.reference_wh_per_km,
            consumption_estimate_wh_per_km: self.range.consumption_wh_per_km(),
            weather: self.weather_summary(),
        }
    }
}

impl VehicleRun {
    fn weather_summary(&self) -> Option<WeatherSummary> {
        let (cabin_end_c, battery_end_c) = self.thermal.temperatures_c()?;
        Some(WeatherSummary {
            ambient_mean_c: if self.ambient_s > 0.0 {
                self.ambient_c_s / self.ambient_s
            } else {
                self.ambient_c.unwrap_or(cabin_end_c)
            },
            hvac_wh: self.hvac_wh,
            battery_thermal_loss_wh: self.vehicle.counters.battery_thermal_loss_wh,
            battery_end_c,
            cabin_end_c,
        })
    }

    /// Cabin and pack temperatures (°C), once an ambient temperature is known.
    #[must_use]
    pub fn temperatures_c(&self) -> Option<(f64, f64)> {
        self.thermal.temperatures_c()
    }
}

fn consumption(energy_wh: f64, distance_m: f64) -> Option<f64> {
    (distance_m >= MIN_CONSUMPTION_DISTANCE_M).then(|| energy_wh / (distance_m / 1000.0))
}

#[allow(clippy::too_many_arguments)] // one event's fields, formatted in one place
fn entered_message(
    state: VehicleState,
    from: VehicleState,
    reason: Reason,
    power_w: f64,
    kind: ChargerKind,
    energy_wh: f64,
    soc: f64,
    km: f64,
) -> String {
    let pct = soc * 100.0;
    let kwh = energy_wh / 1000.0;
    match (state, from, reason) {
        (VehicleState::Depleted, ..) => format!("DEPLETED at km {km:.1}"),
        (VehicleState::Charging, _, r) => format!(
            "CHARGING {:.1} kW {} ({}) at {pct:.0} %",
            power_w / 1000.0,
            kind.as_str(),
            match r {
                Reason::Policy => "policy",
                Reason::Manual => "manual",
                _ => "charger",
            }
        ),
        (VehicleState::Parked, VehicleState::Charging, Reason::TargetReached) => {
            format!("CHARGED to {pct:.0} % (+{kwh:.1} kWh)")
        }
        (VehicleState::Parked, VehicleState::Charging, _) => {
            format!("CHARGING stopped at {pct:.0} % (+{kwh:.1} kWh)")
        }
        (VehicleState::Parked, _, Reason::NoData) => "PARKED (no data)".to_owned(),
        (VehicleState::Parked, ..) => "PARKED".to_owned(),
        (VehicleState::Driving, VehicleState::Charging, _) => {
            format!("DRIVING (charged +{kwh:.1} kWh to {pct:.0} %)")
        }
        (VehicleState::Driving, ..) => "DRIVING".to_owned(),
    }
}
