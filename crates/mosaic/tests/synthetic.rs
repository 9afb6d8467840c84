//! The mosaic of a survey rendered by the simulator along a lawnmower, with a navigation
//! that drifts as dead reckoning does: the registration against the true poses, against the
//! navigation alone, with and without sensor noise; the same input gives the same bytes.

mod common;

use common::{SMALL, survey as render};
use mosaic::{Options, Survey};

fn survey(seed: u64, noise: f64, drift: bool) -> Survey {
    render(SMALL, seed, noise, drift)
}

fn build(s: &Survey, navigation_only: bool) -> mosaic::Mosaic {
    let o = Options {
        navigation_only,
        ..Options::default()
    };
    mosaic::build(s, &o, &mut |_, _, _| {}).expect("a mosaic")
}

#[test]
fn registration_beats_the_drifting_navigation_and_is_subpixel_without_noise() {
    for (noise, bound) in [(0.0, 1.0), (2.0, 2.0)] {
        let s = survey(3, noise, true);
        let m = build(&s, false);
        let nav = build(&s, true);
        let q = m.report.quality.clone().expect("truth");
        let qn = nav.report.quality.clone().expect("truth");
        eprintln!(
            "noise {noise}: registration {:.2} px, navigation alone {:.2} px; {} of {} pairs, {:?} by navigation only; placement {:?}",
            q.registration_rms_px,
            qn.registration_rms_px,
            m.report.pairs_accepted,
            m.report.pairs_tried,
            m.report.navigation_only,
            q.placement
        );
        assert!(
            q.registration_rms_px <= bound,
            "noise {noise}: {:.2} px",
            q.registration_rms_px
        );
        assert!(
            qn.registration_rms_px >= 3.0 * q.registration_rms_px,
            "noise {noise}: {:.2} px against {:.2} px by the navigation alone",
            q.registration_rms_px,
            qn.registration_rms_px
        );
        assert!(
            m.report.coverage.expect("area") >= 0.95,
            "{:?}",
            m.report.coverage
        );
        assert!(
            m.report.navigation_only.is_empty(),
            "{:?}",
            m.report.navigation_only
        );
    }
}

#[test]
fn the_same_survey_gives_the_same_mosaic_and_another_seed_another() {
    let a = build(&survey(5, 2.0, true), false);
    let b = build(&survey(5, 2.0, true), false);
    assert_eq!(a.image.as_raw(), b.image.as_raw());
    assert_eq!(a.origin, b.origin);
    let c = build(&survey(6, 2.0, true), false);
    assert_ne!(a.image.as_raw(), c.image.as_raw());
}

#[test]
fn a_textureless_image_falls_back_to_the_navigation_and_is_named() {
    let mut s = survey(3, 2.0, false);
    // One image flat grey (a featureless patch): no pair of it is accepted.
    let seq = s.shots[14].seq;
    for p in s.shots[14].image.pixels_mut() {
        p[0] = 90;
    }
    let m = build(&s, false);
    assert!(
        m.report.navigation_only.contains(&seq),
        "{:?}",
        m.report.navigation_only
    );
    assert!(
        m.report
            .warnings
            .iter()
            .any(|w| w.contains("placed by the navigation only") && w.contains(&seq.to_string())),
        "{:?}",
        m.report.warnings
    );
}

#[test]
fn with_the_true_navigation_the_registration_neither_turns_nor_scales_the_mosaic() {
    // The navigation is the truth (σ 1 cm): what the pairs share (one texture, one
    // lighting, one fit) must not add up to an overall rotation or scale. Weighed as 40
    // independent points a pair, they shrank the mosaic of the default survey by 0.5 %
    // (this one by 0.1 %, absolute 0.6 px; now 0.01 %, 0.15 px).
    let s = survey(4, 2.0, false);
    let q = build(&s, false).report.quality.expect("truth");
    let [dn, de, rot, scale] = q.placement;
    eprintln!(
        "true navigation: placement {:?}, absolute {:.2} px",
        q.placement, q.absolute_rms_px
    );
    assert!(
        scale.abs() < 3e-4 && rot.abs() < 0.05 && dn.hypot(de) < 0.005,
        "{:?}",
        q.placement
    );
    assert!(q.absolute_rms_px < 0.4, "{:.2} px", q.absolute_rms_px);
}
