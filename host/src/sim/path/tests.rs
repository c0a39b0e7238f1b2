//! Tests of the taught path: the paper loop, arcs, continuity, closest point and key placement.

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

#[test]
fn paper_loop_is_54_m_and_nearly_closes() {
    let p = Path::paper_loop();
    assert!((p.length_m() - 54.0).abs() < 0.01, "{}", p.length_m());
    let a = p.pose_at(0.0);
    assert_eq!(a, PAPER_LOOP_START);
    let b = p.pose_at(p.length_m());
    let gap = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
    // 0.5 m of arc short of closing: a chord of just under 0.5 m.
    assert!(gap > 0.45 && gap < 0.5, "gap {gap}");
    // Total heading change just under one left turn.
    let turned = b.phi_rad - a.phi_rad;
    assert!(turned > 2.0 * PI - 0.3 && turned < 2.0 * PI, "{turned}");
}

#[test]
fn arc_pose_matches_circle_geometry() {
    // Quarter left turn of radius 2 from the origin heading +y ends at (-2, 2) heading +90 deg.
    let p = Path::from_primitives(
        Pose::default(),
        &[Primitive::Arc {
            radius_m: 2.0,
            angle_rad: PI / 2.0,
        }],
        0.01,
    )
    .unwrap();
    let e = p.pose_at(p.length_m());
    assert!((e.x_m + 2.0).abs() < 1e-6 && (e.y_m - 2.0).abs() < 1e-6);
    assert!((e.phi_rad - PI / 2.0).abs() < 1e-6);
    // Every sample lies on the circle centred at (-2, 0).
    for q in p.samples() {
        assert!(((q.x_m + 2.0).hypot(q.y_m) - 2.0).abs() < 1e-9);
    }
}

#[test]
fn heading_is_continuous() {
    let p = Path::paper_loop();
    for w in p.samples().windows(2) {
        // At most the curvature of the sharpest arc (1/2 m) times one step.
        assert!((w[1].phi_rad - w[0].phi_rad).abs() <= 0.5 * 0.01 + 1e-9);
    }
}

#[test]
fn closest_point_recovers_offsets_and_stays_on_its_lap() {
    let p = Path::paper_loop();
    for s in [0.3, 7.0, 20.0, 31.0, 40.0, 50.0] {
        let q = p.pose_at(s).offset(0.4, 0.0, 0.0);
        let c = p.closest(q.x_m, q.y_m, s - 0.5, 3.0);
        assert!((c.s_m - s).abs() < 0.01, "s {s} -> {}", c.s_m);
        assert!((c.distance_m - 0.4).abs() < 1e-3);
        assert!((c.lateral_m - 0.4).abs() < 1e-3);
    }
    // Near the start the end of the loop is only 0.5 m away: the window keeps s near 0.
    let q = p.pose_at(0.1);
    let c = p.closest(q.x_m, q.y_m, 0.0, 3.0);
    assert!(c.s_m < 0.2);
    let end = p.length_m();
    let q = p.pose_at(end - 0.1);
    let c = p.closest(q.x_m, q.y_m, end - 0.2, 3.0);
    assert!(c.s_m > end - 0.2);
}

#[test]
fn point_path_follows_polyline() {
    let pts = [[0.0, 0.0], [0.0, 5.0], [-5.0, 5.0]];
    let p = Path::from_points(&pts, 0.01, 0.05).unwrap();
    assert!((p.length_m() - 10.0).abs() < 1e-9);
    assert!(p.heading_at(2.0).abs() < 1e-9);
    assert!((p.heading_at(8.0) - PI / 2.0).abs() < 1e-9);
    let q = p.pose_at(7.5);
    assert!((q.x_m + 2.5).abs() < 1e-9 && (q.y_m - 5.0).abs() < 1e-9);
    assert!(Path::from_points(&[[1.0, 1.0]], 0.01, 0.05).is_err());
}

#[test]
fn key_positions_respect_spacing_and_path() {
    let p = Path::paper_loop();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let keys = p.key_positions(&mut rng, 1.42, 1.6, 36).unwrap();
    assert_eq!(keys.len(), 36);
    assert_eq!(keys[0], 0.0);
    for w in keys.windows(2) {
        let g = w[1] - w[0];
        assert!((1.42..=1.6).contains(&g), "{g}");
    }
    assert!(keys[35] <= p.length_m());
    // More keys than fit: stops at the end of the path.
    let many = p.key_positions(&mut rng, 1.8, 2.0, 100).unwrap();
    assert!(many.len() < 31 && many.len() > 26);
    assert!(p.key_positions(&mut rng, 2.0, 1.0, 5).is_err());
}

#[test]
fn bad_primitives_are_rejected() {
    assert!(Path::from_primitives(
        Pose::default(),
        &[Primitive::Straight { length_m: -1.0 }],
        0.01
    )
    .is_err());
    assert!(Path::from_primitives(Pose::default(), &[], 0.01).is_err());
}

#[test]
fn an_out_and_back_route_returns_beside_its_start() {
    // 500 m, a U-turn of radius 5 m to the left, 500 m back: the return leg runs 10 m to the
    // left of the outward one, heading the other way, and ends beside the start.
    let pieces = [
        Primitive::Straight { length_m: 500.0 },
        Primitive::UTurn {
            radius_m: 5.0,
            side: Side::Left,
        },
        Primitive::Straight { length_m: 500.0 },
    ];
    let p = Path::from_primitives(Pose::default(), &pieces, 0.01).unwrap();
    assert!((p.length_m() - (1000.0 + 5.0 * PI)).abs() < 1e-9);
    let end = p.pose_at(p.length_m());
    assert!(
        (end.x_m + 10.0).abs() < 1e-6 && end.y_m.abs() < 1e-6,
        "{end:?}"
    );
    assert!((end.phi_rad - PI).abs() < 1e-9);
    // Halfway through the U-turn: 5 m left of the outward leg, 5 m beyond its end.
    // (Between samples the pose is interpolated on the chord: within step^2 / 8R of the arc.)
    let mid = p.pose_at(500.0 + 2.5 * PI);
    assert!(
        (mid.x_m + 5.0).abs() < 1e-5 && (mid.y_m - 505.0).abs() < 1e-5,
        "{mid:?}"
    );
    // To the right, the mirror image.
    let right = Path::from_primitives(
        Pose::default(),
        &[Primitive::UTurn {
            radius_m: 2.0,
            side: Side::Right,
        }],
        0.01,
    )
    .unwrap();
    let e = right.pose_at(right.length_m());
    assert!((e.x_m - 4.0).abs() < 1e-6 && (e.phi_rad + PI).abs() < 1e-9);
    assert!(Path::from_primitives(
        Pose::default(),
        &[Primitive::UTurn {
            radius_m: 0.0,
            side: Side::Left
        }],
        0.01
    )
    .is_err());
}

#[test]
fn a_repeated_chain_of_closed_pieces_drives_the_same_loop_again() {
    // A 2 km loop of two straights and two U-turns, driven three times: each lap ends where it
    // started, and the heading has turned by 2 pi per lap.
    let lap = [
        Primitive::Straight { length_m: 950.0 },
        Primitive::UTurn {
            radius_m: 10.0,
            side: Side::Left,
        },
        Primitive::Straight { length_m: 950.0 },
        Primitive::UTurn {
            radius_m: 10.0,
            side: Side::Left,
        },
    ];
    let p = Path::from_primitives(Pose::default(), &lap.repeat(3), 0.01).unwrap();
    let lap_m = 1900.0 + 20.0 * PI;
    assert!((p.length_m() - 3.0 * lap_m).abs() < 1e-6);
    for k in 1..=3 {
        let e = p.pose_at(k as f64 * lap_m);
        // Within a sample step of the seam the heading is interpolated across the curvature
        // step: within step / R.
        assert!(e.x_m.hypot(e.y_m) < 1e-4, "lap {k}: {e:?}");
        assert!(
            (e.phi_rad - 2.0 * PI * k as f64).abs() < 1e-3,
            "lap {k}: {e:?}"
        );
    }
}
