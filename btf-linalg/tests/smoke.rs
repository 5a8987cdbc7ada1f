//! First smoke tests of the public API.
use ndarray::{Array2, array};

#[test]
fn smoke() {
    let a = array![[1.0_f64, 2.0, 0.5], [3.0, -1.0, 2.0], [0.0, 4.0, 1.0], [2.0, 2.0, -3.0]];
    let svd = btf_linalg::thin_svd(a.view()).unwrap();
    let us = &svd.u * &svd.s;
    let rec = btf_linalg::matmul(us.view(), svd.v.t());
    assert!((&rec - &a).iter().all(|x| x.abs() < 1e-12), "{rec}");
    let (q, r) = btf_linalg::thin_qr(a.view()).unwrap();
    assert!((&btf_linalg::matmul(q.view(), r.view()) - &a).iter().all(|x| x.abs() < 1e-12));
    let ata = btf_linalg::matmul(a.t(), a.view());
    let (w, v) = btf_linalg::symmetric_eigen(ata.view()).unwrap();
    let av = btf_linalg::matmul(ata.view(), v.view());
    assert!((&av - &(&v * &w)).iter().all(|x| x.abs() < 1e-11));
    let (p, rank) = btf_linalg::pseudo_inverse(a.view(), None).unwrap();
    assert_eq!(rank, 3);
    let b: Array2<f64> = array![[1.0], [2.0], [3.0], [4.0]];
    let x = btf_linalg::solve_least_squares(a.view(), b.view()).unwrap();
    let x2 = btf_linalg::matmul(p.view(), b.view());
    assert!((&x - &x2).iter().all(|d| d.abs() < 1e-12));
    let t = btf_linalg::truncated_svd_randomized(a.view(), 2, 1, 1, 7).unwrap();
    assert!((t.s[0] - svd.s[0]).abs() < 1e-12);
    let mut c = a.clone();
    c[(1, 1)] = f64::NAN;
    assert!(matches!(
        btf_linalg::thin_svd(c.view()),
        Err(btf_linalg::Error::NonFinite { row: 1, col: 1, .. })
    ));
}
