//! The detector on drawn images: a target like the simulator's object (a bright box with a
//! dark outline and a dark spot towards one end) on a textured background lit unevenly.

use image::GrayImage;
use proptest::prelude::*;
use vision::{Appearance, Options, find, headless};

/// A pseudo-random value in [0, 1) for a pixel.
fn hash(x: u32, y: u32, seed: u32) -> f64 {
    let mut z =
        (u64::from(x) * 0x9e37_79b9) ^ (u64::from(y) << 32) ^ (u64::from(seed) * 0x85eb_ca6b);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

#[derive(Clone, Copy, Debug)]
struct Drawn {
    centre: [f64; 2],
    /// From up, clockwise (rad).
    axis: f64,
    /// Length, width (px).
    size: [f64; 2],
    /// The spot's end: +1 the head, −1 the tail; 0 no spot.
    spot: f64,
}

/// The target's grey level at (x, y), or `None` off it: the albedo of the simulator's object
/// (0.93, its outline 0.1, its spot 0.16).
fn target_at(t: &Drawn, x: f64, y: f64) -> Option<f64> {
    let (s, c) = t.axis.sin_cos();
    let (dx, dy) = (x - t.centre[0], y - t.centre[1]);
    let along = dx * s - dy * c;
    let across = dx * c + dy * s;
    let (hl, hw) = (t.size[0] / 2.0, t.size[1] / 2.0);
    if along.abs() > hl || across.abs() > hw {
        return None;
    }
    let border = 0.04 * t.size[0];
    Some(if hl - along.abs() < border || hw - across.abs() < border {
        25.0
    } else if t.spot != 0.0 && (along - t.spot * 0.55 * hl).hypot(across) < 0.2 * hw {
        40.0
    } else {
        237.0
    })
}

/// A 640 × 480 image: sand with grain, brighter in the middle (the lights), the targets.
fn draw(targets: &[Drawn], seed: u32, gain: f64) -> GrayImage {
    GrayImage::from_fn(640, 480, |x, y| {
        let (fx, fy) = (f64::from(x), f64::from(y));
        let r2 = ((fx - 320.0) / 320.0).powi(2) + ((fy - 240.0) / 240.0).powi(2);
        let light = gain * (1.0 - 0.45 * r2.min(1.5));
        let mut albedo =
            0.45 + 0.2 * (hash(x / 3, y / 3, seed) - 0.5) + 0.1 * (hash(x, y, seed + 1) - 0.5);
        for t in targets {
            if let Some(v) = target_at(t, fx, fy) {
                albedo = v / 255.0;
            }
        }
        image::Luma([(albedo * light * 200.0).clamp(1.0, 255.0) as u8])
    })
}

fn axis_error(a: f64, b: f64) -> f64 {
    headless(a - b).abs()
}

#[test]
fn the_target_is_found_where_it_was_drawn() {
    let t = Drawn {
        centre: [300.0, 210.0],
        axis: 0.4,
        size: [125.0, 80.0],
        spot: 1.0,
    };
    let img = draw(&[t], 1, 1.0);
    let found = find(&img, [125.0, 80.0], None, &Options::default());
    assert_eq!(found.len(), 1, "{found:?}");
    let c = &found[0];
    assert!(
        (c.centroid[0] - 300.0).hypot(c.centroid[1] - 210.0) < 2.0,
        "{c:?}"
    );
    assert!(axis_error(c.axis, 0.4) < 0.03, "{c:?}");
    // The bright region is the box inside its outline.
    assert!((c.size[0] / 125.0 - 1.0).abs() < 0.15, "{c:?}");
    assert!((c.size[1] / 80.0 - 1.0).abs() < 0.2, "{c:?}");
}

#[test]
fn wrong_sizes_cut_targets_and_dark_frames_find_nothing() {
    let t = Drawn {
        centre: [300.0, 210.0],
        axis: -1.0,
        size: [125.0, 80.0],
        spot: 1.0,
    };
    let img = draw(&[t], 2, 1.0);
    // Twice the size expected: nothing.
    assert!(find(&img, [250.0, 160.0], None, &Options::default()).is_empty());
    // Half: nothing.
    assert!(find(&img, [62.0, 40.0], None, &Options::default()).is_empty());
    // Cut by the border.
    let cut = Drawn {
        centre: [20.0, 210.0],
        ..t
    };
    assert!(
        find(
            &draw(&[cut], 2, 1.0),
            [125.0, 80.0],
            None,
            &Options::default()
        )
        .is_empty()
    );
    // Unlit: nothing.
    assert!(
        find(
            &draw(&[t], 2, 0.04),
            [125.0, 80.0],
            None,
            &Options::default()
        )
        .is_empty()
    );
    // Nonsense sizes.
    assert!(find(&img, [f64::NAN, 80.0], None, &Options::default()).is_empty());
    assert!(find(&img, [0.0, 0.0], None, &Options::default()).is_empty());
}

#[test]
fn the_appearance_tells_the_target_from_a_box_of_its_size() {
    // Sampled from a "mosaic" at another scale and heading.
    let model = Drawn {
        centre: [320.0, 240.0],
        axis: 1.2,
        size: [70.0, 44.0],
        spot: 1.0,
    };
    let mosaic = draw(&[model], 3, 1.0);
    let m = &find(&mosaic, [70.0, 44.0], None, &Options::default())[0];
    let appearance = Appearance::sample(&mosaic, m.centroid, m.axis, m.size).expect("inside");
    let text = appearance.encode();
    let appearance = Appearance::decode(&text).expect("reads back");
    // In a frame: the target turned end over end, and a plain box of the same size.
    let target = Drawn {
        centre: [200.0, 300.0],
        axis: -0.7,
        size: [125.0, 79.0],
        spot: -1.0,
    };
    let decoy = Drawn {
        centre: [470.0, 150.0],
        axis: 0.3,
        size: [125.0, 79.0],
        spot: 0.0,
    };
    let frame = draw(&[target, decoy], 4, 1.0);
    let plain = find(&frame, [125.0, 79.0], None, &Options::default());
    assert_eq!(plain.len(), 2, "both are of the size: {plain:?}");
    let seen = find(
        &frame,
        [125.0, 79.0],
        Some(&appearance),
        &Options::default(),
    );
    let score = |c: &vision::Candidate| c.score.expect("scored");
    assert!(!seen.is_empty());
    assert!((seen[0].centroid[0] - 200.0).abs() < 3.0, "{seen:?}");
    assert!(score(&seen[0]) > 0.8, "{seen:?}");
    // The decoy scores lower, if it passes at all.
    for c in &seen[1..] {
        assert!(score(c) < score(&seen[0]) - 0.1, "{seen:?}");
    }
    // A strict threshold keeps only the target.
    let strict = Options {
        min_score: 0.8,
        ..Options::default()
    };
    let only = find(&frame, [125.0, 79.0], Some(&appearance), &strict);
    assert_eq!(only.len(), 1, "{only:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn anywhere_in_the_frame_at_any_heading(
        x in 120.0f64..520.0,
        y in 110.0f64..370.0,
        axis in -3.2f64..3.2,
        length in 60.0f64..150.0,
        aspect in 1.3f64..2.2,
        seed in 0u32..1000,
    ) {
        let t = Drawn { centre: [x, y], axis, size: [length, length / aspect], spot: 1.0 };
        let img = draw(&[t], seed, 1.0);
        let found = find(&img, t.size, None, &Options::default());
        prop_assert!(!found.is_empty());
        let c = &found[0];
        prop_assert!((c.centroid[0] - x).hypot(c.centroid[1] - y) < 2.5, "{:?}", c);
        prop_assert!(axis_error(c.axis, axis) < 0.05, "{:?}", c);
    }
}

#[test]
fn a_bright_spot_without_an_edge_or_a_textured_patch_is_not_a_target() {
    let t = Drawn {
        centre: [320.0, 240.0],
        axis: 0.3,
        size: [125.0, 80.0],
        spot: 1.0,
    };
    // The lights' spot: a smooth bright ellipse the target's size (refused: no even face;
    // with `max_spread` off it passes).
    let base = draw(&[], 5, 1.0);
    let spot = GrayImage::from_fn(640, 480, |x, y| {
        let (dx, dy) = ((f64::from(x) - 320.0) / 90.0, (f64::from(y) - 240.0) / 60.0);
        let v = f64::from(base.get_pixel(x, y)[0]) * (1.0 + 2.0 * (-(dx * dx + dy * dy)).exp());
        image::Luma([v.min(255.0) as u8])
    });
    assert!(find(&spot, t.size, None, &Options::default()).is_empty());
    // A sharp-edged patch as bright as the target but textured like sand (refused by
    // `max_spread` too).
    let patch = GrayImage::from_fn(640, 480, |x, y| {
        let inside = target_at(&t, f64::from(x), f64::from(y)).is_some();
        let v = f64::from(base.get_pixel(x, y)[0]);
        image::Luma([if inside {
            (v * 2.4).min(255.0) as u8
        } else {
            v as u8
        }])
    });
    assert!(find(&patch, t.size, None, &Options::default()).is_empty());
    // The same with an even face is found: the checks above are what refused them.
    let even = draw(&[t], 5, 1.0);
    assert_eq!(find(&even, t.size, None, &Options::default()).len(), 1);
}

#[test]
fn an_even_bright_box_that_fades_into_a_halo_has_no_edge() {
    let t = Drawn {
        centre: [320.0, 240.0],
        axis: 0.3,
        size: [125.0, 80.0],
        spot: 0.0,
    };
    let halo = Drawn {
        size: [1.6 * 125.0, 1.6 * 80.0],
        ..t
    };
    let base = draw(&[], 6, 1.0);
    // An even face (180) inside a halo (110) that is not bright against the sand but too
    // bright for an edge: 180 / 110 < `min_edge_contrast`.
    let faded = GrayImage::from_fn(640, 480, |x, y| {
        let (fx, fy) = (f64::from(x), f64::from(y));
        image::Luma([if target_at(&t, fx, fy).is_some() {
            180
        } else if target_at(&halo, fx, fy).is_some() {
            110
        } else {
            base.get_pixel(x, y)[0]
        }])
    });
    assert!(find(&faded, t.size, None, &Options::default()).is_empty());
    // Without the edge check it passes: the edge is what refused it.
    let lax = Options {
        min_edge_contrast: 1.0,
        ..Options::default()
    };
    assert_eq!(find(&faded, t.size, None, &lax).len(), 1);
}

#[test]
fn a_face_half_in_shade_keeps_its_axis_from_its_edges() {
    // A mosaic's seam runs slanted across the face: beyond it the face is darker (another
    // view, another exposure). The bright region is then a trapezoid whose moments lean
    // by several degrees; the box's straight edges do not.
    let t = Drawn {
        centre: [330.0, 250.0],
        axis: 1.2,
        size: [130.0, 80.0],
        spot: 0.0,
    };
    let img = draw(&[t], 4, 1.0);
    let (s, c) = t.axis.sin_cos();
    let shaded = GrayImage::from_fn(640, 480, |x, y| {
        let (dx, dy) = (f64::from(x) - 330.0, f64::from(y) - 250.0);
        let (along, across) = (dx * s - dy * c, dx * c + dy * s);
        let v = f64::from(img.get_pixel(x, y)[0]);
        let inside = along.abs() < 0.46 * 130.0 && across.abs() < 0.46 * 80.0;
        let beyond = along < -42.0 + 0.6 * across;
        image::Luma([if inside && beyond {
            (v * 0.45) as u8
        } else {
            v as u8
        }])
    });
    let found = find(&shaded, [130.0, 80.0], None, &Options::default());
    let c = found.first().expect("found");
    assert!(
        axis_error(c.axis, 1.2) < 0.5f64.to_radians(),
        "{c:?}: {:.2}° off",
        axis_error(c.axis, 1.2).to_degrees()
    );
}

#[test]
fn a_target_near_the_frame_edge_is_scored_on_the_cells_in_view() {
    // Close below the camera the target is large, and off centre its appearance grid's
    // margin (1.5 × its box) leaves the frame: the cells in view decide, as long as they
    // are most of the grid and the whole interior. It was dropped before (the search in a
    // current flew over the target and never matched it).
    let model = Drawn {
        centre: [320.0, 240.0],
        axis: 0.3,
        size: [90.0, 56.0],
        spot: 1.0,
    };
    let mosaic = draw(&[model], 5, 1.0);
    let m = &find(&mosaic, [90.0, 56.0], None, &Options::default())[0];
    let appearance = Appearance::sample(&mosaic, m.centroid, m.axis, m.size).expect("inside");
    let target = Drawn {
        centre: [555.0, 260.0],
        axis: 0.1,
        size: [210.0, 134.0],
        spot: 1.0,
    };
    let frame = draw(&[target], 6, 1.0);
    let seen = find(
        &frame,
        [210.0, 134.0],
        Some(&appearance),
        &Options::default(),
    );
    let c = seen.first().expect("scored on the cells in view");
    assert!((c.centroid[0] - 555.0).abs() < 3.0, "{c:?}");
    assert!(c.score.expect("scored") > 0.6, "{c:?}");
}
