//! `fre reproduce` on the shipped scenarios gives the verdicts that the committed
//! results/reproduction/REPORT.md and docs/reproduction.md show: the paper's model on
//! scenarios/baseline.json, then the amended model on scenarios/amended.json.

use crate::common;

use common::{repo_path, scenario};
use fre::backend::Backend;
use fre::model::Precision;
use fre::paper::reproduce::evaluate_claims;
use fre::report::products::reproduction::verdicts_of_report;
use fre::report::text::claim_text::{claims as in_words, Claim};
use fre::report::text::readme::REPRODUCTION;

/// The document that holds the reproduction tables (`fre reproduce --update-readme`).
const GUIDE: &str = "docs/reproduction.md";

fn fresh_claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for path in ["scenarios/baseline.json", "scenarios/amended.json"] {
        let sc = scenario(path);
        let evaluation =
            evaluate_claims(&sc.params, &sc.regimes, &Backend::Cpu(Precision::F64)).unwrap();
        claims.extend(in_words(&evaluation));
    }
    claims
}

fn assert_same(what: &str, committed: &[bool], fresh: &[Claim]) {
    assert_eq!(
        committed.len(),
        fresh.len(),
        "{what} has {} verdicts, the claims are {}",
        committed.len(),
        fresh.len()
    );
    for (c, &was) in fresh.iter().zip(committed) {
        assert_eq!(
            was, c.reproduced,
            "{} {}: {what} says {was}, a fresh run {} ({})",
            c.section, c.statement, c.reproduced, c.measured
        );
    }
}

#[test]
fn the_committed_report_and_readme_match_a_fresh_run() {
    let fresh = fresh_claims();
    let report = std::fs::read_to_string(repo_path("results/reproduction/REPORT.md"))
        .expect("committed REPORT.md");
    assert_same("REPORT.md", &verdicts_of_report(&report), &fresh);
    let readme = std::fs::read_to_string(repo_path(GUIDE)).unwrap();
    let section = REPRODUCTION
        .current(&readme)
        .expect("the reproduction guide's generated section");
    assert_same(GUIDE, &verdicts_of_report(section), &fresh);
}

/// The committed REPORT.md's claim rows, as (section, statement, measured) cells, in order.
fn report_rows(markdown: &str) -> Vec<[String; 3]> {
    markdown
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| §"))
        .filter(|l| {
            l.trim_end().ends_with("| reproduced |") || l.trim_end().ends_with("| not reproduced |")
        })
        .map(|l| {
            // Cells are split on unescaped `|` (the report escapes `|ω − ω_target|` as `\|`).
            let cells: Vec<String> = l
                .replace("\\|", "\u{1}")
                .split('|')
                .map(|c| c.trim().replace('\u{1}', "|"))
                .collect();
            [cells[1].clone(), cells[2].clone(), cells[3].clone()]
        })
        .collect()
}

#[test]
fn the_committed_report_shows_the_values_a_fresh_run_measures() {
    let fresh = fresh_claims();
    let report = std::fs::read_to_string(repo_path("results/reproduction/REPORT.md")).unwrap();
    let rows = report_rows(&report);
    assert_eq!(rows.len(), fresh.len());
    // The measured text carries every value at the precision the report prints it: equal text
    // is agreement within that precision.
    for (row, c) in rows.iter().zip(&fresh) {
        assert_eq!(row[0], c.section);
        assert_eq!(row[1], c.statement);
        assert_eq!(row[2], c.measured, "{} {}", c.section, c.statement);
    }
}

#[test]
fn the_shipped_baseline_reproduces_the_10_1_speed_walls_and_core() {
    let sc = scenario("scenarios/baseline.json");
    let claims =
        in_words(&evaluate_claims(&sc.params, &sc.regimes, &Backend::Cpu(Precision::F64)).unwrap());
    for id in ["speed_band", "walls", "core"] {
        let c = claims.iter().find(|c| c.id == id).unwrap();
        assert!(
            c.reproduced,
            "{} {}: {}",
            c.section, c.statement, c.measured
        );
    }
    // And the committed report reads so, in the paper model's table (the first one).
    let report = std::fs::read_to_string(repo_path("results/reproduction/REPORT.md")).unwrap();
    for statement in [
        "after t = 5 s the speed stays within 0.4 rad/s of ω_target",
        "walls settle near 420 °C",
        "core settles near 480 °C",
    ] {
        let row = report
            .lines()
            .find(|l| l.starts_with("| 10.1 |") && l.contains(statement))
            .unwrap_or_else(|| panic!("no 10.1 row for {statement:?}"));
        assert!(row.trim_end().ends_with("| reproduced |"), "{row}");
    }
}

/// The underspeed onset's split into droop and the derivative's saturation, as REPORT.md and
/// docs/reproduction.md state it, is what a fresh run computes.
#[test]
fn the_underspeed_split_in_the_report_and_readme_matches_a_fresh_run() {
    let sc = scenario("scenarios/baseline.json");
    let u = fre::paper::reproduce::underspeed_cause(
        &sc.params,
        &sc.regimes,
        500.0,
        1.0,
        0.2,
        &Backend::Cpu(Precision::F64),
    )
    .unwrap();
    // The onsets are ordered as the split says: integral action removes the droop, dropping
    // the raw derivative gives authority back, the filter recovers part of it.
    let (pd, pid, pi, pid_f) = (
        u.pd.unwrap(),
        u.pid.unwrap(),
        u.pi.unwrap(),
        u.pid_filtered.unwrap(),
    );
    assert!(pd < pid && pid < pid_f && pid_f <= pi, "{u:?}");
    let text = fre::report::products::reproduction::underspeed_text(&u);
    let report = std::fs::read_to_string(repo_path("results/reproduction/REPORT.md")).unwrap();
    assert!(report.contains(&text), "REPORT.md lacks: {text}");
    let readme = std::fs::read_to_string(repo_path(GUIDE)).unwrap();
    assert!(
        REPRODUCTION.current(&readme).unwrap().contains(&text),
        "{GUIDE} lacks: {text}"
    );
}
