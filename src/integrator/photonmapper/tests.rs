use super::*;

#[test]
fn budgets_share_exactly_over_camera_samples() {
    for (per_pixel, spp) in [(16u32, 512u32), (64, 64), (256, 64), (7, 3), (1, 1000), (8, 16), (4, 16)] {
        let b = Budget::new(per_pixel, spp, salt::GATHER);
        for key in 0..20u64 {
            // any `spp` consecutive camera samples, from any start, take the whole budget
            for start in [0u32, 1, 5, spp / 2, 3 * spp + 1] {
                let total: u32 = (start..start + spp).map(|s| b.count(s, key)).sum();
                assert_eq!(total, per_pixel, "{per_pixel} over {spp} from {start}");
            }
            // no camera sample takes more than its share rounded up
            assert!((0..spp).all(|s| b.count(s, key) <= b.mean.ceil() as u32));
        }
    }
}

/// Every camera sample takes `mean` samples in expectation over the pixel's offset, so that a
/// render of any sample count (one sample, a pass cut short) is unbiased: with an offset fixed
/// at 0, as before, the first camera sample of a 16-sample pass would never gather.
#[test]
fn every_camera_sample_takes_its_share_in_expectation() {
    for (per_pixel, spp) in [(8u32, 16u32), (4, 16), (16, 16), (7, 3), (1, 1000), (24, 16)] {
        let b = Budget::new(per_pixel, spp, salt::CAUSTIC);
        for s in [0u32, 1, 2, 3, 7, spp - 1, spp, 5 * spp + 3] {
            let total: u64 = (0..spp as u64).map(|u| b.count_at_offset(s, u) as u64).sum();
            // exact: Σ_U count = P for every s
            assert_eq!(total, per_pixel as u64, "sample {s} of {per_pixel} over {spp}");
        }
    }
    // and pixel keys give every offset equally often
    let b = Budget::new(4, 16, salt::DIRECT);
    let mut hist = [0u32; 16];
    for key in 0..160_000u64 {
        hist[b.offset(crate::sampler::mix64(key)) as usize] += 1;
    }
    assert!(hist.iter().all(|&h| (h as f64 - 10_000.0).abs() < 500.0), "{hist:?}");
    // budgets at the same pixel take different offsets
    let (g, c) = (Budget::new(8, 16, salt::GATHER), Budget::new(8, 16, salt::CAUSTIC));
    assert!((0..64u64).any(|k| g.offset(k) != c.offset(k)));
}

#[test]
fn aov_names_round_trip() {
    for a in [Aov::Direct, Aov::Caustic, Aov::Indirect, Aov::Photons] {
        assert_eq!(Aov::from_name(a.name()), Some(a));
    }
    assert_eq!(Aov::from_name("albedo"), None);
}
