//! Issue 4: the 1-DOF thesis model's transmissibility, from its model file through the assembly
//! and the Hessenberg frequency response, against the closed form of the base-excited
//! mass–spring–damper |Yc/Yt| = sqrt((K² + (Cω)²)/((K − Mω²)² + (Cω)²)).
use faer::Mat;

#[test]
fn amcoach_transmissibility_matches_closed_form() {
    let v = skyhook::model::load_vehicle("models/amcoach-lateral.json").unwrap();
    let ss = skyhook::linear::assemble(&v, &Default::default()).unwrap();
    let (d0, d1) = (
        ss.disturbance("truck.y").unwrap(),
        ss.disturbance("truck.y.rate").unwrap(),
    );
    let n = ss.a.nrows();
    // excitation e = Yt with Ẏt = ė: x̃ = x − d1 e gives B_e = A d1 + d0, D_e = C d1
    let be = Mat::<f64>::from_fn(n, 1, |i, _| {
        ss.d[(i, d0)] + (0..n).map(|k| ss.a[(i, k)] * ss.d[(k, d1)]).sum::<f64>()
    });
    let iy = ss.state("carbody.y").unwrap();
    let c = Mat::<f64>::from_fn(1, n, |_, j| if j == iy { 1.0 } else { 0.0 });
    let de = Mat::<f64>::from_fn(1, 1, |_, _| ss.d[(iy, d1)]);
    let omegas: Vec<f64> = (0..200)
        .map(|i| 0.1 * 1000f64.powf(i as f64 / 199.0))
        .collect();
    let fr = skyhook::analysis::frequency_response(&ss.a, &be, &c, &de, &omegas).unwrap();
    let (m, k, cc) = (
        ss.second_order.m[(0, 0)],
        ss.second_order.k[(0, 0)],
        ss.second_order.c[(0, 0)],
    );
    for (i, &w) in omegas.iter().enumerate() {
        let want =
            ((k * k + (cc * w).powi(2)) / ((k - m * w * w).powi(2) + (cc * w).powi(2))).sqrt();
        let got = fr.value(i, 0, 0).norm();
        // a 2-state solve: error ≲ c·n·ε·κ(jωI − A); κ ≤ ~1e4 here (ω up to 100 rad/s against a
        // 6.3 rad/s mode), so 1e-10 relative is ample and still fails on any modelling error
        assert!(
            (got - want).abs() <= 1e-10 * want,
            "ω = {w}: {got} vs {want}"
        );
    }
}
