//! Picking a muscle in the arm view, checked against what the GPU drew: the anatomical
//! arm's frame is rendered offscreen (the machine's Vulkan adapter, lavapipe here) once
//! plain and once with muscle `k` highlighted in magenta (shaded, as every surface is);
//! the pixels that changed are where `k` is drawn visibly (on top, or under the
//! translucent bones), and a pick at those pixels must name `k`.

use handwheel::edges::protocol::{frame_from_signals, meta, signals_of};
use handwheel::model::{ArmChoice, Model};
use handwheel::sim::{run, ParamsPatch, RunParams};

use handwheel_viewer::offscreen::{headless_context, Canvas};
use handwheel_viewer::viewer::{View, Viewer};

const SIZE: (u32, u32) = (480, 360);

/// Magenta-ish: red and blue well above green.
fn is_highlight(px: &[u8]) -> bool {
    px[0] > px[1].saturating_add(60) && px[2] > px[1].saturating_add(60)
}

/// Pixels (x, y) of the target.
type Pixels = Vec<(u32, u32)>;

/// The anatomical arm at the end of a 0.5 s run, in the arm view, rendered once plain and
/// once per muscle highlighted: the viewer, and for each muscle the pixels (x, y) where
/// its highlight shows, i.e. where it is drawn visibly.
fn highlighted_pixels() -> (Viewer, Vec<Pixels>, Vec<String>) {
    let paper = Model::paper().unwrap();
    let model = paper.for_arm(ArmChoice::Anatomical).unwrap();
    let patch = ParamsPatch {
        arm: Some(ArmChoice::Anatomical),
        duration_s: Some(0.5),
        ..Default::default()
    };
    let params = RunParams::from_patch(model, &patch).unwrap();
    let out = run(model, &params).unwrap();
    assert!(out.failure.is_none());
    let record = &out.records[out.records.len() - 1];
    let frame = frame_from_signals(model, &params, &signals_of(record, model));

    let (ctx, _) = headless_context().unwrap();
    let mut viewer = Viewer::new(ctx);
    viewer.view = View::Arm;
    viewer.set_meta(meta(model, &params, 1));
    viewer.push_frame(frame).unwrap();
    let canvas = Canvas::new(&viewer.ctx, SIZE.0, SIZE.1);
    let mut plain = Vec::new();
    canvas.render(&mut viewer, &mut plain).unwrap();
    let mut rgba = Vec::new();
    let mut pixels = Vec::new();
    for k in 0..model.muscles.len() {
        viewer.highlight = Some(k);
        canvas.render(&mut viewer, &mut rgba).unwrap();
        pixels.push(
            rgba.chunks(4)
                .zip(plain.chunks(4))
                .enumerate()
                .filter(|(_, (px, before))| px != before && is_highlight(px))
                .map(|(i, _)| (i as u32 % SIZE.0, i as u32 / SIZE.0))
                .collect(),
        );
    }
    viewer.highlight = None;
    let names = model.muscles.names().iter().map(|n| n.to_string()).collect();
    (viewer, pixels, names)
}

#[test]
fn a_pick_where_a_muscle_is_drawn_names_that_muscle() {
    let (viewer, drawn, _) = highlighted_pixels();
    let (mut muscles_seen, mut pixels, mut right) = (0, 0, 0);
    for (k, drawn) in drawn.iter().enumerate() {
        if drawn.len() < 20 {
            continue; // hidden behind another muscle at this pose
        }
        muscles_seen += 1;
        for &(x, y) in drawn {
            pixels += 1;
            let picked = viewer.pick_muscle(x as f32 + 0.5, y as f32 + 0.5, SIZE.0, SIZE.1);
            if picked == Some(k) {
                right += 1;
            }
        }
    }
    println!("{muscles_seen} muscles drawn; {right} of {pixels} of their pixels pick them");
    assert!(muscles_seen >= 10, "only {muscles_seen} muscles in view");
    // The tube's silhouette and the projected centre line's reach differ by a pixel at the
    // edges; inside, the pick is the muscle drawn.
    assert!(right as f64 >= 0.9 * pixels as f64, "{right} of {pixels}");
    // The top-left corner is background.
    assert_eq!(viewer.pick_muscle(1.0, 1.0, SIZE.0, SIZE.1), None);
}

#[test]
fn the_muscles_inside_the_bones_show_through_them() {
    // BRA, TRImed and ANC run along the humerus and the ulna, inside the drawn bones'
    // radii: with the bones opaque (alpha 1, as before they were translucent) not one of
    // their pixels showed at this pose, and 10 of the 23 muscles showed on 20 pixels or
    // more. Translucent, each shows, and most muscles do.
    let (_, drawn, names) = highlighted_pixels();
    let count = |name: &str| drawn[names.iter().position(|n| n == name).unwrap()].len();
    for name in ["BRA", "TRImed", "ANC"] {
        assert!(count(name) >= 20, "{name}: {} pixels show", count(name));
    }
    let seen = drawn.iter().filter(|d| d.len() >= 20).count();
    println!(
        "{seen} of {} muscles show on 20 pixels or more: {:?}",
        names.len(),
        names
            .iter()
            .zip(&drawn)
            .map(|(n, d)| (n.as_str(), d.len()))
            .collect::<Vec<_>>()
    );
    assert!(seen >= 15, "only {seen} muscles show");
}

#[test]
fn the_rim_under_the_cursor_is_the_servers_grip_angle() {
    // The server's own grip points (model/wheel.rs), seen through the arm view's camera,
    // cast back onto the wheel by the viewer.
    let model = Model::paper().unwrap();
    let params = RunParams::defaults(&model);
    let out = run(&model, &params).unwrap();
    let record = &out.records[300];
    let frame = frame_from_signals(&model, &params, &signals_of(record, &model));
    let theta = frame.wheel_angle_rad;
    let (ctx, _) = headless_context().unwrap();
    let mut viewer = Viewer::new(ctx);
    viewer.view = View::Arm;
    viewer.set_meta(meta(&model, &params, 1));
    viewer.push_frame(frame).unwrap();
    let camera = viewer.orbit.camera(SIZE.0 as f32 / SIZE.1 as f32);
    let mut checked = 0;
    for g in (0..=180).step_by(15) {
        let p = model.wheel.grip_point((g as f64).to_radians(), theta).position;
        let px = camera
            .view_proj
            .project_point3(glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32));
        let (x, y) = (
            (px.x + 1.0) * 0.5 * SIZE.0 as f32,
            (1.0 - px.y) * 0.5 * SIZE.1 as f32,
        );
        if !(0.0..SIZE.0 as f32).contains(&x) || !(0.0..SIZE.1 as f32).contains(&y) {
            continue;
        }
        let back = viewer.grip_deg_at(x, y, SIZE.0, SIZE.1).expect("on the wheel");
        assert!((back - g as f64).abs() < 0.1, "grip {g}: the cursor says {back}");
        checked += 1;
    }
    assert!(checked >= 8, "only {checked} grips in view");
    // The hand is drawn where the frame's wrist is: at the grip point of the run's grip.
    let hand = viewer.hand_px(SIZE.0, SIZE.1).expect("in view");
    let grip = viewer.grip_deg_at(hand.x, hand.y, SIZE.0, SIZE.1).unwrap();
    assert!(
        (grip - params.grip_deg).abs() < 1.0,
        "the hand is at grip {grip}, the run's is {}",
        params.grip_deg
    );
}

#[test]
fn the_reference_arm_is_drawn_as_a_ghost_where_its_frame_has_it() {
    // Two frames of the default run far apart in time: the ghost of the one drawn over
    // the other changes pixels, and only near where the ghost's arm is.
    let model = Model::paper().unwrap();
    let params = RunParams::defaults(&model);
    let out = run(&model, &params).unwrap();
    let frame = |k: usize| frame_from_signals(&model, &params, &signals_of(&out.records[k], &model));
    let (ctx, _) = headless_context().unwrap();
    let mut viewer = Viewer::new(ctx);
    viewer.view = View::Arm;
    viewer.set_meta(meta(&model, &params, 1));
    viewer.push_frame(frame(300)).unwrap();
    let canvas = Canvas::new(&viewer.ctx, SIZE.0, SIZE.1);
    let (mut plain, mut ghosted) = (Vec::new(), Vec::new());
    canvas.render(&mut viewer, &mut plain).unwrap();
    let reference = frame(500);
    let elbow = reference.elbow;
    viewer.ghost = Some(reference);
    canvas.render(&mut viewer, &mut ghosted).unwrap();
    let changed: Vec<(f32, f32)> = plain
        .chunks(4)
        .zip(ghosted.chunks(4))
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .map(|(i, _)| ((i as u32 % SIZE.0) as f32, (i as u32 / SIZE.0) as f32))
        .collect();
    assert!(changed.len() > 200, "the ghost changed {} pixels", changed.len());
    // The ghost's elbow is on screen among the changed pixels.
    let camera = viewer.orbit.camera(SIZE.0 as f32 / SIZE.1 as f32);
    let p =
        camera
            .view_proj
            .project_point3(glam::Vec3::new(elbow[0] as f32, elbow[1] as f32, elbow[2] as f32));
    let (x, y) = (
        (p.x + 1.0) * 0.5 * SIZE.0 as f32,
        (1.0 - p.y) * 0.5 * SIZE.1 as f32,
    );
    let nearest = changed
        .iter()
        .map(|(cx, cy)| (cx - x).hypot(cy - y))
        .fold(f32::INFINITY, f32::min);
    assert!(
        nearest < 3.0,
        "no changed pixel within 3 px of the ghost's elbow ({nearest})"
    );
    viewer.ghost = None;
    canvas.render(&mut viewer, &mut ghosted).unwrap();
    assert_eq!(plain, ghosted, "without the ghost, the same image");
}
