//! The independent check values of CHECKS.md, matched to 1e-6 (m, or s for
//! times). The requests are the documents' own JSON, sent through the same
//! decoding path as the CLI and the service.

use gaitplan::api;
use gaitplan::plan::evaluate::Report;
use gaitplan::plan::report::InstantKind;

struct Check {
    file: &'static str,
    min: f64,
    min_time: f64,
    min_kind: InstantKind,
    mean: f64,
    pivot_error: f64,
    events: &'static [f64],
    /// (t, zmp_x, region_min, region_max)
    rows: [(f64, f64, f64, f64); 4],
}

const CHECKS: [Check; 3] = [
    Check {
        file: "tests/data/check_a.json",
        min: -0.251292510,
        min_time: 0.015939854,
        min_kind: InstantKind::ContactSwitch,
        mean: -0.019182940,
        pivot_error: 0.006844887,
        events: &[0.015939854, 0.156524950],
        rows: [
            (0.0, -0.197511108, -0.100000000, 0.400000000),
            (0.1, 0.322919085, 0.132374879, 0.414699448),
            (0.45, 0.545941041, 0.400000000, 0.630000000),
            (0.9, 0.315248791, 0.400000000, 0.630000000),
        ],
    },
    Check {
        file: "tests/data/check_b.json",
        min: -0.126759261,
        min_time: 0.9,
        min_kind: InstantKind::PhaseBoundaryLeft,
        mean: 0.057523419,
        pivot_error: 0.000740741,
        events: &[],
        rows: [
            (0.0, 0.259121092, -0.100000000, 0.630000000),
            (0.1, 0.293113501, -0.100779399, 0.644340940),
            (0.45, 0.432080359, 0.400000000, 0.630000000),
            (0.9, 0.756759261, 0.400000000, 0.630000000),
        ],
    },
    Check {
        file: "tests/data/check_c.json",
        min: 0.015910482,
        min_time: 0.9,
        min_kind: InstantKind::PhaseBoundaryLeft,
        mean: 0.077767266,
        pivot_error: 0.006224831,
        events: &[0.061385237, 0.157178946],
        rows: [
            (0.0, 0.114089518, -0.100000000, 0.400000000),
            (0.1, 0.248166377, 0.131843070, 0.415107013),
            (0.45, 0.448582789, 0.400000000, 0.630000000),
            (0.9, 0.614089518, 0.400000000, 0.630000000),
        ],
    },
];

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-6,
        "{what}: got {got:.9}, want {want:.9}"
    );
}

fn run(c: &Check) -> Report {
    let body = std::fs::read(c.file).unwrap();
    api::evaluate_json(&body).unwrap()
}

#[test]
fn check_values_match_to_a_micrometre() {
    for c in &CHECKS {
        let r = run(c);
        let m = &r.margin;
        close("min", m.min, c.min);
        close("min_time", m.min_time, c.min_time);
        assert_eq!(m.min_kind, c.min_kind, "{}", c.file);
        close("mean", m.mean, c.mean);
        close("pivot_error", m.pivot_error, c.pivot_error);
        assert_eq!(m.swing_clearance, None);
        assert!(m.warnings.is_empty());
        assert_eq!(m.events.len(), c.events.len(), "{}", c.file);
        for (&got, &want) in m.events.iter().zip(c.events) {
            close("event", got, want);
        }
        let s = r.series.as_ref().expect("the checks ask for the series");
        assert_eq!(s.t.len(), 181);
        for &(t, zmp, lo, hi) in &c.rows {
            let i = s.t.iter().position(|&x| (x - t).abs() < 1e-9).unwrap();
            close("zmp_x", s.zmp_x[i], zmp);
            close("region_min", s.region_min[i], lo);
            close("region_max", s.region_max[i], hi);
        }
    }
}
