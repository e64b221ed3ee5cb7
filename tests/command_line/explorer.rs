//! `explorer.html` in a real browser (Debian's chromium, headless, from `file://`): the page of
//! a fresh sweep, of a four-axis sweep (its slice controls), of `fre eval`'s points (no map) and
//! the shipped design_space page (117 810 records, drawn from a sample) each load with no
//! console error; the scatter draws one mark per drawn record and the map one per cell of its
//! slice; a scripted drag over the scatter (real pointer events) changes the table's row count;
//! and a screenshot is taken. `.ci/run` installs chromium; without it this suite says it is
//! skipped, and fails under `CI`.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{fre_command, ran, repo_path};

fn chromium() -> Option<&'static str> {
    let found = Command::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        common::skip_unless_ci("chromium is missing", ".ci/run installs Debian's chromium");
        return None;
    }
    Some("chromium")
}

/// Chromium's arguments for a headless run with its own profile in `work`.
fn headless(work: &Path) -> Vec<String> {
    vec![
        "--headless".into(),
        "--no-sandbox".into(),
        "--disable-gpu".into(),
        "--hide-scrollbars".into(),
        "--window-size=1300,1000".into(),
        format!("--user-data-dir={}", work.join("profile").display()),
        // Lets the page's script finish (rendering, the scripted drag) before the dump.
        "--virtual-time-budget=60000".into(),
    ]
}

/// What the page measured of itself, opened with `?test`.
fn measure(browser: &str, page: &Path, work: &Path) -> serde_json::Value {
    let url = format!("file://{}?test", page.canonicalize().unwrap().display());
    let o = Command::new(browser)
        .args(headless(work))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&o.stdout);
    let start = dom.find("<pre id=\"fre-test\">").unwrap_or_else(|| {
        panic!(
            "{}: the page did not finish its test: {dom:.2000}",
            page.display()
        )
    });
    let rest = &dom[start + "<pre id=\"fre-test\">".len()..];
    let json = &rest[..rest.find("</pre>").unwrap()];
    let json = json
        .replace("&quot;", "\"")
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    serde_json::from_str(&json).unwrap()
}

/// Asserts what every page must show (module docs); returns the measurements.
fn check(browser: &str, page: &Path, work: &Path, with_map: bool) -> serde_json::Value {
    let m = measure(browser, page, work);
    let shown = page.display();
    assert_eq!(
        m["errors"],
        serde_json::json!([]),
        "{shown}: console errors"
    );
    assert_eq!(m["marks"], m["drawn"], "{shown}: a mark per drawn record");
    assert!(m["drawn"].as_u64().unwrap() > 0, "{shown}: something drawn");
    if with_map {
        assert_eq!(
            m["mapMarks"], m["mapCells"],
            "{shown}: a cell per grid point of the slice"
        );
        assert!(
            m["sliceOk"].as_bool().unwrap(),
            "{shown}: the slice controls cut the map"
        );
    }
    let (before, after) = (m["before"].as_u64().unwrap(), m["after"].as_u64().unwrap());
    assert_eq!(
        before,
        m["drawn"].as_u64().unwrap(),
        "{shown}: the table starts whole"
    );
    assert!(
        after < before,
        "{shown}: the brush filtered the table ({before} → {after})"
    );
    m
}

fn screenshot(browser: &str, page: &Path, work: &Path, png: &Path) {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let o = Command::new(browser)
        .args(headless(work))
        .arg(format!("--screenshot={}", png.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    let bytes = std::fs::read(png)
        .unwrap_or_else(|_| panic!("no screenshot: {}", String::from_utf8_lossy(&o.stderr)));
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "a screenshot of the page"
    );
}

fn sweep(dir: &Path, scenario: &str) -> PathBuf {
    let out = dir.join(
        scenario
            .rsplit('/')
            .next()
            .unwrap()
            .trim_end_matches(".json"),
    );
    ran(fre_command(dir)
        .args(["sweep", &repo_path(scenario).display().to_string()])
        .args(["--backend", "cpu", "--quiet", "--out"])
        .arg(&out))
    .ok();
    out.join("explorer.html")
}

#[test]
fn a_sweep_s_explorer_works_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let dir = common::scratch("explorer", "sweep");
    let page = sweep(&dir, "tests/scenarios/shard_grid.json");
    let m = check(browser, &page, &dir, true);
    assert_eq!(m["drawn"], 20, "a small sweep is drawn whole");
    assert_eq!(m["slices"], 0, "a two-axis sweep has no slice control");
    screenshot(browser, &page, &dir, &dir.join("shot.png"));
    let page = sweep(&dir, "tests/scenarios/four_axis.json");
    let m = check(browser, &page, &dir, true);
    assert_eq!(
        (m["drawn"].as_u64(), m["slices"].as_u64()),
        (Some(270), Some(2))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_point_list_s_explorer_has_no_map() {
    let Some(browser) = chromium() else { return };
    let dir = common::scratch("explorer", "eval");
    let mut points = String::from("kp,kd\n");
    for k in 0..30 {
        points += &format!("{},{}\n", 0.2 + 0.05 * k as f64, 0.01 * k as f64);
    }
    std::fs::write(dir.join("points.csv"), points).unwrap();
    ran(fre_command(&dir).args(["eval", "points.csv", "--backend", "cpu", "--quiet"])).ok();
    let m = check(
        browser,
        &dir.join("results/points.csv.eval/explorer.html"),
        &dir,
        false,
    );
    assert_eq!(
        (m["drawn"].as_u64(), m["mapMarks"].as_u64()),
        (Some(30), Some(0))
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Text that must reach the page as text: markup, comment and script openers, quotes, NUL,
/// U+2028/U+2029, and payloads that would set `window.frePwned` if they ran.
const HOSTILE: &[&str] = &[
    "Compare <!--<script> tags",
    "</script><script>window.frePwned = true</script>",
    "<img src=x onerror=\"window.frePwned = true\">",
    "a \u{2028} b \u{2029} c & d ' \" \\ `${window.frePwned = true}`",
    "<![CDATA[ ]]> <!-- --> <svg onload=window.frePwned=true>",
];

/// A random hostile string: fragments of [`HOSTILE`] and odd characters, from `seed`.
fn random_hostile(seed: &mut u64) -> String {
    let mut next = || {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        *seed
    };
    let pieces = [
        "<",
        ">",
        "</",
        "<!--",
        "-->",
        "<script",
        "</script",
        "&",
        "\"",
        "'",
        "\u{0}",
        "\u{2028}",
        "\u{2029}",
        "\\",
        "é",
        "\u{feff}",
        "window.frePwned=true",
        " ",
    ];
    let n = 4 + (next() % 24) as usize;
    (0..n)
        .map(|_| {
            if next() % 4 == 0 {
                let h = HOSTILE[(next() % HOSTILE.len() as u64) as usize];
                h.to_string()
            } else {
                pieces[(next() % pieces.len() as u64) as usize].to_string()
            }
        })
        .collect()
}

#[test]
fn any_text_of_a_study_is_inert_in_its_page() {
    let Some(browser) = chromium() else { return };
    let dir = common::scratch("explorer", "hostile");
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut descriptions: Vec<String> = HOSTILE.iter().map(|s| s.to_string()).collect();
    descriptions.truncate(2);
    descriptions.extend((0..2).map(|_| random_hostile(&mut seed)));
    for (k, description) in descriptions.iter().enumerate() {
        // As a scenario's description (its name is letters, digits, `_` and `-`).
        // shard_grid.json under another name and description (`extends` takes no sweep).
        let scenario = dir.join(format!("s{k}.json"));
        let mut grid: serde_json::Value = serde_json::from_slice(
            &std::fs::read(repo_path("tests/scenarios/shard_grid.json")).unwrap(),
        )
        .unwrap();
        grid["name"] = format!("s{k}").into();
        grid["description"] = description.as_str().into();
        grid["extends"] = repo_path("scenarios/baseline.json")
            .display()
            .to_string()
            .into();
        std::fs::write(&scenario, grid.to_string()).unwrap();
        let out = dir.join(format!("s{k}"));
        ran(fre_command(&dir)
            .args(["sweep", scenario.to_str().unwrap(), "--quiet", "--out"])
            .arg(&out))
        .ok();
        let m = check(browser, &out.join("explorer.html"), &dir, true);
        assert_eq!(m["executed"], false, "{description:?} ran as script");
        assert_eq!(m["drawn"], 20, "{description:?}");
    }
    // As a points file's name (its stem names the study); NUL cannot be in a file name.
    for name in [
        "<!--<script>",
        "<script>window.frePwned=true<!--",
        "a\u{2028}b&c'\"",
    ] {
        let file = format!("{name}.csv");
        std::fs::write(dir.join(&file), "kp\n0.5\n0.6\n0.7\n0.8\n").unwrap();
        let out = dir.join("points-out");
        let _ = std::fs::remove_dir_all(&out);
        ran(fre_command(&dir)
            .args(["eval", &file, "--set", "t_end=1", "--quiet", "--out"])
            .arg(&out))
        .ok();
        let m = measure(browser, &out.join("explorer.html"), &dir);
        assert_eq!(m["errors"], serde_json::json!([]), "{name:?}");
        assert_eq!(m["executed"], false, "{name:?} ran as script");
        assert_eq!(m["drawn"], 4, "{name:?}");
        assert_eq!(
            m["title"],
            format!("fre explorer: {name}"),
            "the name shown as written"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_design_space_explorer_draws_a_sample_of_its_records() {
    let Some(browser) = chromium() else { return };
    let dir = common::scratch("explorer", "design-space");
    let page = repo_path("results/design_space/explorer.html");
    let m = check(browser, &page, &dir, true);
    let (total, drawn) = (m["total"].as_u64().unwrap(), m["drawn"].as_u64().unwrap());
    assert_eq!(total, 117_810);
    assert!(
        drawn < total && drawn <= fre::report::explorer::MAX_DRAWN as u64 + 100,
        "drawn {drawn} of {total}: a sample (and the front)"
    );
    screenshot(browser, &page, &dir, &dir.join("shot.png"));
    let _ = std::fs::remove_dir_all(&dir);
}
