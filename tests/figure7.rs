//! The seed's section 5 (Figure 7): drops in front of six grey stripes under an overcast sky are brighter than
//! their background and nearly independent of it.

#[path = "../examples/common/figure7.rs"]
mod stripes;

#[test]
fn drops_are_brighter_than_the_stripes_and_nearly_independent_of_them() {
    let stripes = stripes::measure(&stripes::scene(), 2);
    for (k, s) in stripes.iter().enumerate() {
        assert!(s.drop > s.background, "stripe {k}: drop {} not brighter than {}", s.drop, s.background);
    }
    let span = |v: Vec<f64>| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let bg = span(stripes.iter().map(|s| s.background).collect());
    // The stripes' radiances are 0.6 × (0.8 … 0.03).
    assert!((bg - 0.6 * (0.8 - 0.03)).abs() < 0.01, "background span {bg}");
    // The control, one uniform grey behind the drops: what the stripes add to a drop is under 1 % of how much
    // the backgrounds differ (a drop sees the whole board, a few degrees of its 165° field). The drops differ
    // among themselves by their height (each sees a little more ground or sky), not by their background.
    let mean = stripes.iter().map(|s| s.background).sum::<f64>() / 6.0;
    let control = stripes::measure(&stripes::uniform_control(mean as f32), 2);
    for (k, (s, c)) in stripes.iter().zip(&control).enumerate() {
        let from_background = (s.drop - c.drop).abs();
        assert!(from_background < 0.01 * bg, "stripe {k}: the background moves its drop by {from_background}");
    }
    assert!(span(stripes.iter().map(|s| s.drop).collect()) < 0.25 * bg);
}
