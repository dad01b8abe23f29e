//! The ideal semi-active damper (thesis Sec 5.2, eqs 5.2.4–5.2.6) never asks for more than the
//! skyhook force and never pushes against it: F_a = F_d, F_a = 0, or (locked, eq 5.2.6) a force of
//! the same sign as F_d and no larger.
use skyhook::sim::{load_case, simulate};

fn check(file: &str, expect_lock: bool) {
    let case = load_case(file).unwrap();
    let r = simulate(&case.plant, &case.settings).unwrap();
    let tr = &r.trace;
    let (mut slip, mut zero, mut locked) = (0, 0, 0);
    for i in 0..tr.t.len() {
        let (fa, fd) = (tr.force[i], tr.desired[i]);
        // 1 N + 1e-9 relative: F_d is recorded from the carbody velocity, the lock test used the
        // truck's, equal to RK4 accuracy while locked
        let tol = 1.0 + 1e-9 * fd.abs();
        if fa == 0.0 {
            zero += 1;
        } else if (fa - fd).abs() <= 1e-12 * fd.abs() {
            slip += 1;
        } else {
            assert!(
                fa * fd >= 0.0 && fa.abs() <= fd.abs() + tol,
                "{file} t {}: Fa {fa} N, Fd {fd} N",
                tr.t[i]
            );
            locked += 1;
        }
    }
    eprintln!("{file}: {slip} slipping, {zero} zero, {locked} locked records");
    assert!(slip > 0 && zero > 0);
    assert_eq!(locked > 0, expect_lock, "{file}: {locked} locked records");
}

#[test]
fn listing_law_is_skyhook_or_zero() {
    check("models/cases/semi-active-1000.json", false);
}

#[test]
fn lock_up_force_is_bounded_by_the_skyhook_force() {
    check("models/cases/semi-active-1000-lockup.json", true);
}
