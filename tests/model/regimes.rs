//! Each regime of the classifier from a scenario file that really lands in it
//! (`tests/scenarios/regime_*.json`; `steady` is the shipped baseline).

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

for_each_backend!(steady, |b| assert_regime(
    b,
    "scenarios/baseline.json",
    Regime::Steady
));
for_each_backend!(oscillatory, |b| assert_regime(
    b,
    "tests/scenarios/regime_oscillatory.json",
    Regime::Oscillatory
));
for_each_backend!(stall, |b| assert_regime(
    b,
    "tests/scenarios/regime_stall.json",
    Regime::Stall
));
for_each_backend!(thermal_collapse, |b| assert_regime(
    b,
    "tests/scenarios/regime_thermal_collapse.json",
    Regime::ThermalCollapse
));
for_each_backend!(overspeed, |b| assert_regime(
    b,
    "tests/scenarios/regime_overspeed.json",
    Regime::Overspeed
));
for_each_backend!(underspeed, |b| assert_regime(
    b,
    "tests/scenarios/regime_underspeed.json",
    Regime::Underspeed
));
for_each_backend!(invalid, |b| assert_regime(
    b,
    "tests/scenarios/regime_invalid.json",
    Regime::Invalid
));
