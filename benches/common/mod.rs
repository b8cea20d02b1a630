//! What more than one bench walks.

/// Both feet at rest at the origin, seven steps of 0.3 m turning by π/14
/// each, and a closing step beside the last (W = 0.2 m), as JSON.
pub fn quarter_turn() -> String {
    let (mut c, w) = ([0.0f64, 0.0], 0.1);
    let place = |c: [f64; 2], yaw: f64, i: usize| {
        let (side, w) = if i.is_multiple_of(2) {
            ("left", w)
        } else {
            ("right", -w)
        };
        format!(
            r#"{{"side": "{side}", "x": {}, "y": {}, "yaw": {yaw}}}"#,
            c[0] - w * yaw.sin(),
            c[1] + w * yaw.cos()
        )
    };
    let mut steps = vec![place(c, 0.0, 0), place(c, 0.0, 1)];
    for k in 1..=7 {
        let yaw = std::f64::consts::FRAC_PI_2 * k as f64 / 7.0;
        c = [c[0] + 0.3 * yaw.cos(), c[1] + 0.3 * yaw.sin()];
        steps.push(place(c, yaw, k + 1));
    }
    steps.push(place(c, std::f64::consts::FRAC_PI_2, 9));
    format!("[{}]", steps.join(", "))
}
