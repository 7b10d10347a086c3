//! Builds without the `embree` feature know it is missing and say how to get it.

#[test]
fn availability_follows_the_feature() {
    assert_eq!(
        patchtrace::accel::embree_available(),
        cfg!(feature = "embree")
    );
    let msg = patchtrace::accel::EMBREE_MISSING;
    assert!(msg.contains("libembree-dev") && msg.contains("--features embree"));
}
