//! Each regime of the classifier (every one of `Regime::ALL`) from a scenario file that really
//! lands in it (`tests/scenarios/regime_*.json`; `steady` is the shipped baseline), on every
//! backend.

use crate::common;

use common::{scenario, Backend};
use fre::model::{classify, Regime};

fn assert_regime(b: Backend, file: &str, expected: Regime) {
    let sc = scenario(file);
    let r = b.run_one(&sc.params);
    let got = classify(&r, &sc.params, &sc.regimes);
    println!(
        "{b:?} {file}: {got} (mean ω {:.2}, swing {:.2}, slope {:.2}, walls {:.1} °C, dark {:.2}, EM saturated {:.2})",
        r.omega_mean,
        r.omega_max - r.omega_min,
        r.omega_slope,
        r.t_wall_mean,
        r.dark_fraction,
        r.em_saturated_fraction
    );
    assert_eq!(got, expected, "{file}: {r:?}");
}

/// The scenario that lands in `regime`: a match, so that a new regime does not compile until it
/// has one here.
fn scenario_of(regime: Regime) -> &'static str {
    match regime {
        Regime::Steady => "scenarios/baseline.json",
        Regime::Oscillatory => "tests/scenarios/regime_oscillatory.json",
        Regime::Stall => "tests/scenarios/regime_stall.json",
        Regime::ThermalCollapse => "tests/scenarios/regime_thermal_collapse.json",
        Regime::Overspeed => "tests/scenarios/regime_overspeed.json",
        Regime::Underspeed => "tests/scenarios/regime_underspeed.json",
        Regime::Transient => "tests/scenarios/regime_transient.json",
        Regime::Invalid => "tests/scenarios/regime_invalid.json",
    }
}

for_each_backend!(every_regime_from_its_own_scenario, |b| {
    for regime in Regime::ALL {
        assert_regime(b, scenario_of(regime), regime);
    }
});
