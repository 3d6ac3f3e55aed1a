//! Split renders: passes rendered in separate batches (through bytes, as between machines) and
//! merged in any batch order give one machine's image bit for bit; damaged or mismatched
//! batches are errors.

use std::path::Path;

use caustica::render::{Budget, Silent};
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

fn merge_error(s: &Session, batches: &[caustica::passes::PassBatch]) -> String {
    match s.merge_passes(batches) {
        Ok(_) => panic!("the merge should have failed"),
        Err(e) => e,
    }
}

fn session(integrator: &str) -> Session {
    session_in(integrator, false)
}

/// [`session`] in spectral transport when `spectral` is set.
fn session_in(integrator: &str, spectral: bool) -> Session {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/builtin-cornell.xml");
    let opts = LoadOptions { params: vec![("res".into(), "20".into())], spectral, ..Default::default() };
    let mut s = Session::load_file(&path, &opts).unwrap();
    s.set_integrator(integrator).unwrap();
    if integrator == "vcm" || integrator == "bdpt" {
        s.set_param("samples_per_pass", "2").unwrap();
    }
    if integrator == "photonmapper" {
        // small passes, so that a few samples make several of them
        s.set_param("spp_per_pass", "2").unwrap();
        s.set_param("photons_per_pass", "3000").unwrap();
        s.set_param("caustic_photons_per_pass", "3000").unwrap();
        s.set_param("gather_rays", "16").unwrap();
    }
    s
}

/// Also in spectral transport, where a photon mapper's pass carries its own wavelengths (and
/// the pilot's radii those of pass 0, whichever pass a machine renders first).
#[test]
fn split_passes_merge_to_one_machines_image() {
    let runs = [
        ("path", false),
        ("photonmapper", false),
        ("vcm", false),
        ("bdpt", false),
        ("path", true),
        ("photonmapper", true),
    ];
    for (integrator, spectral) in runs {
        let s = session_in(integrator, spectral);
        let samples = 11;
        let settings = RenderSettings { budget: Budget::samples(samples), seed: Some(5), threads: Some(2) };
        let one = s.render(&settings, &Silent);
        let plan = s.pass_plan(Some(samples)).unwrap();
        assert_eq!(plan.iter().sum::<u32>(), samples);
        let n = plan.len() as u32;
        assert!(n >= 3, "{integrator}: {plan:?}");
        // three batches, rendered out of order on one thread each, through bytes
        let ranges = [2..n, 0..1, 1..2];
        let one_thread = RenderSettings { threads: Some(1), ..settings.clone() };
        let batches: Vec<_> = ranges
            .iter()
            .map(|r| {
                let b = s.render_passes(Some(samples), r.clone(), &one_thread, &Silent).unwrap().unwrap();
                s.pass_batch_from_bytes(&b.to_bytes()).unwrap()
            })
            .collect();
        let merged = s.merge_passes(&batches).unwrap();
        assert_eq!(merged.samples, one.samples);
        assert_eq!(merged.passes, one.passes);
        let (a, b) = (merged.image().pixels, one.image().pixels);
        let same = a.iter().zip(&b).all(|(x, y)| {
            x.r.to_bits() == y.r.to_bits() && x.g.to_bits() == y.g.to_bits() && x.b.to_bits() == y.b.to_bits()
        });
        assert!(same, "{integrator}: the merged image differs from one machine's");
        assert!(a.iter().any(|c| c.r > 0.0));
        // and a different seed gives a different image
        let other = RenderSettings { seed: Some(6), ..settings.clone() };
        let c = s.render_passes(Some(samples), 0..n, &other, &Silent).unwrap().unwrap();
        assert_ne!(s.merge_passes(&[c]).unwrap().image().pixels, b, "{integrator}");
    }
}

#[test]
fn bad_batches_are_errors() {
    let s = session("path");
    let settings = RenderSettings { seed: Some(1), threads: Some(1), ..Default::default() };
    let n = s.pass_plan(Some(8)).unwrap().len() as u32;
    let a = s.render_passes(Some(8), 0..1, &settings, &Silent).unwrap().unwrap();
    let b = s.render_passes(Some(8), 1..n, &settings, &Silent).unwrap().unwrap();
    // a missing pass, a pass twice, no batches
    assert!(merge_error(&s, std::slice::from_ref(&b)).contains("pass 0 is missing"));
    assert!(merge_error(&s, &[a.clone(), a.clone(), b.clone()]).contains("more than one batch"));
    assert!(s.merge_passes(&[]).is_err());
    // batches of another seed or sample count
    let other_seed = RenderSettings { seed: Some(2), ..settings.clone() };
    let c = s.render_passes(Some(8), 1..n, &other_seed, &Silent).unwrap().unwrap();
    assert!(merge_error(&s, &[a.clone(), c]).contains("different renders"));
    // ranges outside the plan
    assert!(s.render_passes(Some(8), 0..n + 1, &settings, &Silent).is_err());
    assert!(s.render_passes(Some(8), 2..2, &settings, &Silent).is_err());
    // damaged bytes: every prefix and a flipped magic are errors, not panics
    let bytes = a.to_bytes();
    for cut in (0..bytes.len()).step_by(97) {
        assert!(s.pass_batch_from_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut bad = bytes.clone();
    bad[0] ^= 1;
    assert!(s.pass_batch_from_bytes(&bad).is_err());
    let mut long = bytes.clone();
    long.push(0);
    assert!(s.pass_batch_from_bytes(&long).is_err());
    // a huge tile size claimed in a short buffer
    let mut huge = bytes;
    let at = huge.len() - a.passes[0].tiles.iter().map(|t| t.data().len() * 4 + 24).sum::<usize>() + 8;
    huge[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(s.pass_batch_from_bytes(&huge).is_err());
    // a tile placed far outside the image (its x0 near i32::MAX would overflow the merge)
    let mut far = a.to_bytes();
    let first_tile = far.len() - a.passes[0].tiles.iter().map(|t| t.data().len() * 4 + 24).sum::<usize>();
    far[first_tile..first_tile + 4].copy_from_slice(&(i32::MAX - 1).to_le_bytes());
    assert!(s.pass_batch_from_bytes(&far).unwrap_err().contains("outside"));
    // integrators whose passes depend on each other
    let sppm = session("sppm");
    assert!(sppm.pass_plan(Some(4)).unwrap_err().contains("sppm"));
    assert!(sppm.render_passes(Some(4), 0..1, &settings, &Silent).is_err());
    // sppm in a scene with media is refused too, and volpath splits
    let fog = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fog-lens.xml");
    let opts = LoadOptions { params: vec![("res".into(), "8".into())], ..Default::default() };
    let mut fog = Session::load_file(&fog, &opts).unwrap();
    fog.set_integrator("sppm").unwrap();
    assert!(fog.pass_plan(Some(4)).unwrap_err().contains("sppm"));
    fog.set_integrator("volpath").unwrap();
    let b = fog.render_passes(Some(2), 0..2, &settings, &Silent).unwrap().unwrap();
    let one = fog.render(&RenderSettings { budget: Budget::samples(2), ..settings.clone() }, &Silent);
    assert_eq!(fog.merge_passes(&[b]).unwrap().image().pixels, one.image().pixels);
    // a batch of another integrator
    let pm = session("photonmapper");
    assert!(merge_error(&pm, &[a]).contains("'path'"));
}

/// The photon mapper's preparation (pilot radii, or one-shot maps with their trees and
/// irradiance) made once and sent as bytes gives every batch the passes one machine renders.
#[test]
fn passes_from_a_shared_preparation_merge_to_one_machines_image() {
    for one_shot in [false, true] {
        let s = if one_shot {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/builtin-cornell.xml");
            let opts = LoadOptions { params: vec![("res".into(), "20".into())], ..Default::default() };
            let mut s = Session::load_file(&path, &opts).unwrap();
            s.set_integrator("photonmapper").unwrap();
            for (k, v) in [("progressive", "false"), ("global_photons", "4000"), ("caustic_photons", "4000")] {
                s.set_param(k, v).unwrap();
            }
            s
        } else {
            session("photonmapper")
        };
        let samples = 9;
        let settings = RenderSettings { budget: Budget::samples(samples), seed: Some(4), threads: Some(2) };
        let one = s.render(&settings, &Silent);
        let prepared = s.prepare_passes(Some(samples), &settings, &Silent).unwrap().unwrap();
        assert!(prepared.len() > 1000, "{one_shot}: {} bytes", prepared.len());
        let n = s.pass_plan(Some(samples)).unwrap().len() as u32;
        let batches: Vec<_> = [0..1, 1..n]
            .into_iter()
            .map(|r| {
                let b =
                    s.render_prepared_passes(Some(samples), r, &settings, Some(&prepared), &Silent).unwrap().unwrap();
                s.pass_batch_from_bytes(&b.to_bytes()).unwrap()
            })
            .collect();
        let merged = s.merge_passes(&batches).unwrap();
        let bits = |o: &caustica::render::RenderOutput| {
            o.image().pixels.iter().flat_map(|p| [p.r.to_bits(), p.g.to_bits(), p.b.to_bits()]).collect::<Vec<_>>()
        };
        assert_eq!(bits(&merged), bits(&one), "one-shot: {one_shot}");
        // the batches use the preparation they are given rather than making their own: one made
        // with another seed (other pilot photons, other maps) changes the image
        let other = RenderSettings { seed: Some(5), ..settings.clone() };
        let altered = s.prepare_passes(Some(samples), &other, &Silent).unwrap().unwrap();
        assert_ne!(altered, prepared);
        let b = s.render_prepared_passes(Some(samples), 0..n, &settings, Some(&altered), &Silent).unwrap().unwrap();
        assert_ne!(bits(&s.merge_passes(&[b]).unwrap()), bits(&one), "one-shot: {one_shot}");
        // damaged preparations are errors, never panics
        for cut in [3, prepared.len() / 2, prepared.len() - 1] {
            assert!(s.render_prepared_passes(Some(samples), 0..1, &settings, Some(&prepared[..cut]), &Silent).is_err());
        }
    }
}

/// A merger counts as held only the passes that arrive ahead of the next one to merge: batches
/// in order hold nothing, and one that arrives early is held until the passes before it come.
#[test]
fn a_merger_holds_only_the_passes_that_arrive_early() {
    use caustica::film::{Film, Filter};
    use caustica::passes::Merger;
    let s = session("path");
    let samples = 3;
    let settings = RenderSettings { budget: Budget::samples(samples), seed: Some(5), threads: Some(1) };
    let n = s.pass_plan(Some(samples)).unwrap().len() as u32;
    assert!(n >= 3, "{n} passes");
    let batch = |r: std::ops::Range<u32>| s.render_passes(Some(samples), r, &settings, &Silent).unwrap().unwrap();
    let merger_for = |b: &caustica::passes::PassBatch| {
        let film = Film::new(b.key.width, b.key.height, b.key.layers as usize, Filter::Box);
        Merger::new(film, Vec::new(), "spp")
    };
    let (first, second, rest) = (batch(0..1), batch(1..2), batch(2..n));
    let mut in_order = merger_for(&first);
    for b in [first.clone(), second.clone(), rest.clone()] {
        in_order.add(b).unwrap();
    }
    assert_eq!((in_order.merged(), in_order.peak_held_bytes()), (n, 0));
    let mut out_of_order = merger_for(&first);
    out_of_order.add(rest).unwrap();
    let early = out_of_order.held_bytes();
    assert!(early > 0);
    out_of_order.add(first).unwrap();
    assert_eq!(out_of_order.held_bytes(), early, "pass 0 merged on arrival, the rest still early");
    out_of_order.add(second).unwrap();
    assert_eq!((out_of_order.merged(), out_of_order.held_bytes(), out_of_order.peak_held_bytes()), (n, 0, early));
}
