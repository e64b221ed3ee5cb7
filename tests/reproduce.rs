//! `fre reproduce` on the shipped baseline gives the verdicts that the committed
//! results/reproduction/REPORT.md shows.

mod common;

use common::{repo_path, scenario};
use fre::backend::Backend;
use fre::explore::reproduce::{evaluate_claims, verdicts_of_report};
use fre::model::Precision;

#[test]
fn the_committed_report_matches_a_fresh_run() {
    let sc = scenario("scenarios/baseline.json");
    let claims = evaluate_claims(&sc.params, &sc.regimes, &Backend::Cpu(Precision::F64)).unwrap();
    let report = std::fs::read_to_string(repo_path("results/reproduction/REPORT.md"))
        .expect("committed REPORT.md");
    let committed = verdicts_of_report(&report);
    let fresh: Vec<bool> = claims.iter().map(|c| c.reproduced).collect();
    assert_eq!(
        committed.len(),
        claims.len(),
        "REPORT.md has {} rows, the claims are {}",
        committed.len(),
        claims.len()
    );
    for ((c, &was), &now) in claims.iter().zip(&committed).zip(&fresh) {
        assert_eq!(
            was, now,
            "{} {}: REPORT.md says {was}, a fresh run {now} ({})",
            c.section, c.statement, c.measured
        );
    }
}
