//! The paper's scene is seen along the whole route (method.md §5): from every pose on the 54 m loop and
//! in a 1 m band around it, with headings within 0.2 rad of the tangent, both paper cameras looking
//! up image at least 10 of the 12 corners.

use vpf_host::camera::Camera;
use vpf_host::sim::path::Path;
use vpf_host::sim::render::visible_count;
use vpf_host::sim::scene::Scene;

#[test]
fn every_pose_near_the_loop_sees_at_least_ten_corners() {
    let path = Path::paper_loop();
    let scene = Scene::paper();
    assert_eq!(scene.len(), 12);
    for camera in [
        Camera::paper_paracatadioptric_6_2(),
        Camera::paper_hypercatadioptric_6_1(),
    ] {
        let mut worst = usize::MAX;
        let mut poses = 0;
        let n = (path.length_m() / 0.05).floor() as usize;
        for k in 0..=n {
            let on_path = path.pose_at(k as f64 * 0.05);
            for lateral_m in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                for dphi_rad in [-0.2, 0.0, 0.2] {
                    let pose = on_path.offset(lateral_m, 0.0, dphi_rad);
                    let seen = visible_count(&camera, &scene, &pose, 0.0);
                    assert!(
                        seen >= 10,
                        "{}x{} camera sees {seen} corners at {pose:?}",
                        camera.width_px(),
                        camera.height_px()
                    );
                    worst = worst.min(seen);
                    poses += 1;
                }
            }
        }
        assert!(poses > 15_000);
        assert!(worst >= 10);
    }
}

#[test]
fn the_scene_is_not_trivially_visible() {
    // Guards the test above: the same corners lowered to 5 m leave the field of view from parts
    // of the loop, so the visibility check does bite.
    let low: Vec<[f64; 3]> = Scene::paper()
        .points()
        .iter()
        .map(|p| [p[0], p[1], 5.0])
        .collect();
    let scene = Scene::from_points(low).unwrap();
    let path = Path::paper_loop();
    let camera = Camera::paper_paracatadioptric_6_2();
    let worst = (0..540)
        .map(|k| visible_count(&camera, &scene, &path.pose_at(k as f64 * 0.1), 0.0))
        .min()
        .unwrap();
    assert!(worst < 10, "{worst}");
}
