use super::*;

#[test]
fn budgets_share_exactly_over_camera_samples() {
    for (per_pixel, spp) in [(16u32, 512u32), (64, 64), (256, 64), (7, 3), (1, 1000)] {
        let b = Budget::new(per_pixel, spp);
        let total: u32 = (0..spp).map(|s| b.count(s)).sum();
        assert_eq!(total, per_pixel, "{per_pixel} over {spp}");
        // no camera sample takes more than its share rounded up
        assert!((0..spp).all(|s| b.count(s) <= b.mean.ceil() as u32));
    }
}

#[test]
fn aov_names_round_trip() {
    for a in [Aov::Direct, Aov::Caustic, Aov::Indirect, Aov::Photons] {
        assert_eq!(Aov::from_name(a.name()), Some(a));
    }
    assert_eq!(Aov::from_name("albedo"), None);
}
