//! Prints the README's table of the current EVs against their official figures:
//! WLTC (wall) vs declared WLTP, and the EPA two-cycle estimate vs the EPA label.
//! Every file as shipped: the fitted powertrain set (or the file's sourced override), the
//! car's base load on (type-approval and EPA tests measure the car's own load), wall energy
//! = battery energy / the charging efficiency. WLTC at curb + 100 kg; UDDS/HWFET at EPA's
//! loaded vehicle weight, curb + 300 lb (136 kg). EPA label ≈ unadjusted two-cycle wall
//! energy / 0.7 (EPA's derived 5-cycle factor for BEVs; `recordings/epa/README.md`), with the
//! combined figure 55 % UDDS + 45 % HWFET.
//! Run: `cargo run --release --example official_compare`.
use std::path::Path;

use evshadow::app::cycles::builtin_cycle;
use evshadow::app::epa::EpaBench;
use evshadow::app::vehicles::{load_vehicle, vehicle_files};
use evshadow::sim::time::Timestamp;
use evshadow::sim::vehicle::{StepContext, Vehicle};

/// EPA's loaded vehicle weight adds 300 lb to the curb weight.
const EPA_ADDED_KG: f64 = 300.0 * 0.453_592_37;

fn main() -> anyhow::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles");
    let wltc = builtin_cycle("wltc").expect("bundled")?;
    let bench = EpaBench::new();
    println!(
        "| vehicle | drive model | WLTC wall Wh/km | WLTP declared | Δ | EPA 2-cycle /0.7 | EPA label | Δ |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|");
    for f in vehicle_files(&dir)? {
        let v = load_vehicle(&f)?;
        let p = &v.params;
        let o = p.official.clone();
        if o.wltp_wh_per_km.is_none() && o.epa_wh_per_km.is_none() {
            continue;
        }
        let mut veh = Vehicle::new(v.model(100.0));
        for m in wltc.steps(Timestamp::ZERO) {
            veh.step(&StepContext::new(&m), p.auxiliaries.base_w);
        }
        let c = &veh.counters;
        let w = c.battery_net_wh() / (c.distance_m / 1000.0) / p.charging.efficiency;
        let (udds, hwfet) = bench.vehicle_wall_wh_per_km(&v, p.mass.curb_mass_kg + EPA_ADDED_KG);
        let epa = (0.55 * udds + 0.45 * hwfet) / 0.7;
        let cell = |sim: f64, off: Option<f64>| match off {
            Some(x) => (
                format!("{x:.0}"),
                format!("{:+.1} %", (sim - x) / x * 100.0),
            ),
            None => ("n/a".into(), "n/a".into()),
        };
        let (wo, wd) = cell(w, o.wltp_wh_per_km);
        let (eo, ed) = cell(epa, o.epa_wh_per_km);
        let model = match (p.motor.map_loss_scale, p.motor.own_loss_factor) {
            (Some(s), _) => format!("maps × {s}"),
            (None, Some(f)) => format!("fitted × {f} (own EPA rows)"),
            (None, None) => "fitted".to_owned(),
        };
        println!(
            "| {} | {model} | {w:.0} | {wo} | {wd} | {epa:.0} | {eo} | {ed} |",
            p.name
        );
    }
    Ok(())
}
