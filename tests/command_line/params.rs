//! The parameter table, row by row: every row's default, set-by-name, unit and bound behave as
//! the row says, the struct serialises exactly the table's fields, and docs/guide.md's parameter
//! reference is the table. Generated from `PARAMS`, so a new parameter is tested by its row.

use crate::common;

use common::{repo_path, scenario};
use fre::model::params::{Bound, DefaultSource, PARAMS};
use fre::model::scenario::params_from_json;
use fre::model::{validate, Params};
use fre::report::products::params_table::params_markdown;
use fre::report::text::readme::PARAMETERS;

#[test]
fn the_struct_serialises_exactly_the_table_s_fields_in_order() {
    let keys = |p: &Params| -> Vec<String> {
        let json = serde_json::to_value(p).unwrap();
        json.as_object().unwrap().keys().cloned().collect()
    };
    let names: Vec<String> = PARAMS.iter().map(|s| s.name.to_string()).collect();
    let p = scenario("scenarios/baseline.json").params;
    let sampled = Params {
        t_s: Some(0.002),
        ..p.clone()
    };
    assert_eq!(keys(&sampled), names);
    // An unset sample period is left out, so that the identity (the JSON) of every study
    // without one is what it was before `t_s` existed.
    let without: Vec<String> = names.into_iter().filter(|n| n != "t_s").collect();
    assert_eq!(keys(&p), without);
}

#[test]
fn a_missing_field_takes_the_row_s_default_or_is_an_error_naming_it() {
    let sc = scenario("scenarios/baseline.json");
    for spec in PARAMS {
        let mut base = sc.base_json.clone();
        base.remove(spec.name);
        let parsed = params_from_json(&base, "test");
        let mut want: Params = sc.params.clone();
        if (spec.reset)(&mut want) {
            assert_ne!(spec.provenance, DefaultSource::Open, "{}", spec.name);
            assert_eq!(parsed.unwrap(), want, "{}: default", spec.name);
        } else {
            assert_eq!(spec.provenance, DefaultSource::Open, "{}", spec.name);
            let e = parsed.unwrap_err().to_string();
            assert!(
                e.contains(&format!("missing field `{}`", spec.name)),
                "{}: {e}",
                spec.name
            );
        }
    }
}

/// Values the row's bound refuses.
fn outside(bound: Bound) -> Vec<f64> {
    match bound {
        Bound::Finite => vec![f64::NAN, f64::INFINITY],
        Bound::Positive => vec![0.0, -1.0, f64::NAN],
        Bound::NonNegative => vec![-1e-9, f64::NAN],
        Bound::Temperature => vec![-273.2, f64::NEG_INFINITY],
        Bound::UpTo { max, .. } => vec![0.0, max * 1.01],
        Bound::Chambers => vec![0.0, 33.0],
        Bound::Choice(_) => vec![],
    }
}

#[test]
fn set_by_name_unit_and_bound_behave_as_each_row_says() {
    let base = scenario("scenarios/baseline.json").params;
    assert!(validate(&base).is_ok());
    for spec in PARAMS {
        assert_eq!(Params::unit_of(spec.name), spec.unit, "{}", spec.name);
        let mut p = base.clone();
        if let Bound::Choice(names) = spec.bound {
            assert!(p.set_numeric(spec.name, 1.0).is_err(), "{}", spec.name);
            assert!(names.len() >= 2, "{}", spec.name);
            // Each name of the choice parses, any other is refused naming the field.
            for n in names {
                let mut json = scenario("scenarios/baseline.json").base_json;
                json.insert(spec.name.into(), (*n).into());
                let parsed = params_from_json(&json, "t")
                    .unwrap_or_else(|e| panic!("{} = {n}: {e}", spec.name));
                // And writes back as the same name.
                let written = serde_json::to_value(&parsed).unwrap();
                assert_eq!(written[spec.name], *n, "{}", spec.name);
            }
            // The default is one of the names.
            assert!(names.contains(&(spec.default)().as_str()), "{}", spec.name);
            let mut json = scenario("scenarios/baseline.json").base_json;
            json.insert(spec.name.into(), "no_such_choice".into());
            let e = params_from_json(&json, "t").unwrap_err().to_string();
            assert!(e.contains(spec.name), "{e}");
            continue;
        }
        // Set by name: a value inside the bound reads back, and the run still validates.
        // An unset option (no per-coil cap) is set to 1 (a 1 N m cap).
        let inside = (spec.effective)(&base).unwrap_or(1.0);
        let moved = if spec.bound == Bound::Chambers {
            inside + 1.0
        } else {
            inside * 0.999 + if inside == 0.0 { 1e-3 } else { 0.0 }
        };
        p.set_numeric(spec.name, moved).unwrap();
        assert_eq!((spec.get)(&p), Some(moved), "{}", spec.name);
        assert!(
            validate(&p).is_ok(),
            "{} = {moved}: {:?}",
            spec.name,
            validate(&p)
        );
        // Outside the bound: refused, naming the field.
        for v in outside(spec.bound) {
            let mut q = base.clone();
            q.set_numeric(spec.name, v).unwrap();
            let e = validate(&q).expect_err(&format!("{} = {v} must be refused", spec.name));
            assert_eq!(e.field, spec.name, "{} = {v}: {e}", spec.name);
        }
    }
    assert!(base.clone().set_numeric("no_such_param", 1.0).is_err());
}

#[test]
fn the_readme_s_parameter_reference_is_the_table() {
    let readme = std::fs::read_to_string(repo_path("docs/guide.md")).unwrap();
    let section = PARAMETERS
        .current(&readme)
        .expect("docs/guide.md has the parameter reference markers");
    assert_eq!(
        section.trim(),
        params_markdown().trim(),
        "docs/guide.md's parameter reference is stale: run `fre params --update-readme docs/guide.md`"
    );
}

/// The parameters the paper leaves open are the table's `left_open` rows, one source: every
/// `open` row (no default) is one, and so is each the baseline scenario calibrates though fre
/// gives it a default (`t_core0`); the baseline's notes, which say so in words, name exactly
/// those, so the prose cannot drift from the table the decision's model check reads.
#[test]
fn the_parameters_the_paper_leaves_open_are_the_table_s_left_open_rows() {
    let left_open: Vec<&str> = PARAMS
        .iter()
        .filter(|s| s.left_open)
        .map(|s| s.name)
        .collect();
    for s in PARAMS {
        if s.provenance == DefaultSource::Open {
            assert!(s.left_open, "{}: open, so left open", s.name);
        }
    }
    assert!(left_open.contains(&"t_core0"), "{left_open:?}");
    let baseline: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_path("scenarios/baseline.json")).unwrap(),
    )
    .unwrap();
    let noted: Vec<&str> = baseline["notes"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(_, note)| note.as_str().is_some_and(|n| n.starts_with("open")))
        .map(|(name, _)| name.as_str())
        .collect();
    assert_eq!(noted, left_open, "baseline.json's notes against the table");
}
