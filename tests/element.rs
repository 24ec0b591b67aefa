//! Element kernel tests: every expected number is derived independently of
//! the kernel (finite differences, rigid-body motion, statics of a free body,
//! the textbook Euler–Bernoulli stiffness carried through rigid offsets).

use crate::common::Rng;
use flexlink_solver::element::*;
use flexlink_solver::scenario::AxialStrain;

/// A random element, with eq. (6)'s strain measure or the chord's (about
/// half each), so that every check below covers both.
fn random_props(rng: &mut Rng) -> ElementProps {
    let strain = if rng.range(0.0, 1.0) < 0.5 {
        AxialStrain::Paper
    } else {
        AxialStrain::Chord
    };
    random_props_of(rng).with_strain(strain)
}

fn random_props_of(rng: &mut Rng) -> ElementProps {
    let leo = rng.range(0.05, 0.4);
    let lri = rng.range(0.0, 0.3) * leo;
    let lrr = rng.range(0.0, 0.3) * leo;
    ElementProps::new(
        leo,
        lri,
        lrr,
        rng.range(1e6, 1e8),
        rng.range(1.0, 50.0),
        0.72,
        0.0,
        1e-4,
    )
}

/// Reference configuration of an element rotated by `psi` and translated.
fn rigid_config(p: &ElementProps, x0: f64, y0: f64, psi: f64) -> [f64; 6] {
    [
        x0,
        y0,
        psi,
        x0 + p.leo * psi.cos(),
        y0 + p.leo * psi.sin(),
        psi,
    ]
}

fn random_deformed(rng: &mut Rng, p: &ElementProps) -> [f64; 6] {
    let psi = rng.range(-3.0, 3.0);
    let mut q = rigid_config(p, rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), psi);
    // large deformations: 20 % of the length, ±0.8 rad
    for k in [0, 1, 3, 4] {
        q[k] += rng.range(-0.2, 0.2) * p.leo;
    }
    q[2] += rng.range(-0.8, 0.8);
    q[5] += rng.range(-0.8, 0.8);
    q
}

#[test]
fn rigid_body_motion_gives_no_force_and_no_energy() {
    let mut rng = Rng::new(1);
    for _ in 0..200 {
        let p = random_props(&mut rng);
        let q = rigid_config(
            &p,
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-10.0, 10.0),
        );
        let mut f = [0.0; 6];
        let u = elastic_forces(&p, &q, &mut f);
        let scale = p.ka * p.leo; // a force of the size a 100 % strain would make
        assert!(u.abs() < 1e-24 * scale * p.leo, "U = {u}");
        for v in f {
            assert!(v.abs() < 1e-12 * scale, "force {v} vs scale {scale}");
        }
        // A rigid-body velocity (translation + rotation about any point) has zero deformation rate.
        let (vx, vy, w) = (
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-2.0, 2.0),
        );
        let (cx, cy) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let qd = [
            vx - w * (q[1] - cy),
            vy + w * (q[0] - cx),
            w,
            vx - w * (q[4] - cy),
            vy + w * (q[3] - cx),
            w,
        ];
        let dd = deformation_rate(&kinematics(&p, &q), &qd);
        for v in dd {
            assert!(v.abs() < 1e-12, "deformation rate {v} for a rigid velocity");
        }
    }
}

#[test]
fn forces_are_the_gradient_of_the_strain_energy() {
    let mut rng = Rng::new(2);
    for _ in 0..200 {
        let p = random_props(&mut rng);
        let q = random_deformed(&mut rng, &p);
        let mut f = [0.0; 6];
        elastic_forces(&p, &q, &mut f);
        let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let energy = |q: &[f64; 6]| strain_energy(&p, &kinematics(&p, q).d);
        for k in 0..6 {
            let h = 1e-6 * if k % 3 == 2 { 1.0 } else { p.leo };
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let fd = -(energy(&qp) - energy(&qm)) / (2.0 * h);
            let scale = if k % 3 == 2 { fmax * p.leo } else { fmax };
            assert!(
                (fd - f[k]).abs() <= 1e-6 * scale,
                "dof {k}: fd {fd} vs {}",
                f[k]
            );
        }
    }
}

#[test]
fn internal_forces_are_in_equilibrium() {
    let mut rng = Rng::new(3);
    for _ in 0..200 {
        let p = random_props(&mut rng);
        let q = random_deformed(&mut rng, &p);
        let mut f = [0.0; 6];
        elastic_forces(&p, &q, &mut f);
        let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((f[0] + f[3]).abs() < 1e-12 * fmax);
        assert!((f[1] + f[4]).abs() < 1e-12 * fmax);
        let moment = q[0] * f[1] - q[1] * f[0] + f[2] + q[3] * f[4] - q[4] * f[3] + f[5];
        let arm = q.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        assert!(
            moment.abs() < 1e-11 * fmax * arm,
            "moment about the origin {moment}"
        );
    }
}

#[test]
fn tangent_stiffness_is_the_jacobian_of_the_forces() {
    let mut rng = Rng::new(4);
    for _ in 0..100 {
        let p = random_props(&mut rng);
        let q = random_deformed(&mut rng, &p);
        let kt = tangent_stiffness(&p, &q);
        let kmax = kt.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for b in 0..6 {
            let h = 1e-7 * if b % 3 == 2 { 1.0 } else { p.leo };
            let (mut qp, mut qm) = (q, q);
            qp[b] += h;
            qm[b] -= h;
            let (mut fp, mut fm) = ([0.0; 6], [0.0; 6]);
            elastic_forces(&p, &qp, &mut fp);
            elastic_forces(&p, &qm, &mut fm);
            for a in 0..6 {
                let fd = -(fp[a] - fm[a]) / (2.0 * h);
                let scale = (kt[a][a].abs() * kt[b][b].abs()).sqrt().max(1e-6 * kmax);
                assert!(
                    (fd - kt[a][b]).abs() < 1e-5 * scale,
                    "K[{a}][{b}] = {} vs fd {fd}",
                    kt[a][b]
                );
                assert!(
                    (kt[a][b] - kt[b][a]).abs() < 1e-9 * kmax,
                    "K_t not symmetric"
                );
            }
        }
    }
}

/// Textbook Euler–Bernoulli element stiffness of length `l` in local
/// (u_i, v_i, φ_i, u_j, v_j, φ_j).
fn euler_bernoulli(ea: f64, ei: f64, l: f64) -> [[f64; 6]; 6] {
    let (a, b, c, d) = (ea / l, 12.0 * ei / l.powi(3), 6.0 * ei / l.powi(2), ei / l);
    [
        [a, 0.0, 0.0, -a, 0.0, 0.0],
        [0.0, b, c, 0.0, -b, c],
        [0.0, c, 4.0 * d, 0.0, -c, 2.0 * d],
        [-a, 0.0, 0.0, a, 0.0, 0.0],
        [0.0, -b, -c, 0.0, b, -c],
        [0.0, c, 2.0 * d, 0.0, -c, 4.0 * d],
    ]
}

#[test]
fn linear_stiffness_is_euler_bernoulli_through_rigid_offsets() {
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let (leo, ea, ei) = (
            rng.range(0.05, 0.4),
            rng.range(1e6, 1e9),
            rng.range(1.0, 50.0),
        );
        let (lri, lrr) = (rng.range(0.0, 0.3) * leo, rng.range(0.0, 0.3) * leo);
        let strain = if rng.range(0.0, 1.0) < 0.5 {
            AxialStrain::Paper
        } else {
            AxialStrain::Chord
        };
        let p = ElementProps::new(leo, lri, lrr, ea, ei, 1.0, 0.0, 0.0).with_strain(strain);
        let psi = rng.range(-3.0, 3.0);
        let kt = tangent_stiffness(&p, &rigid_config(&p, 0.3, -0.2, psi));
        // Flexible part's end displacements in element axes from nodal ones
        // (small rotations): left end = node i + lri·θ_i transverse, right end =
        // node j − lrr·θ_j transverse. B maps local nodal (u, v, θ) to them; Q
        // rotates global to element axes.
        let mut bm = [[0.0; 6]; 6];
        for k in 0..6 {
            bm[k][k] = 1.0;
        }
        bm[1][2] = lri;
        bm[4][5] = -lrr;
        let (c, s) = (psi.cos(), psi.sin());
        let mut qm = [[0.0; 6]; 6];
        for blk in [0, 3] {
            qm[blk][blk] = c;
            qm[blk][blk + 1] = s;
            qm[blk + 1][blk] = -s;
            qm[blk + 1][blk + 1] = c;
            qm[blk + 2][blk + 2] = 1.0;
        }
        let keb = euler_bernoulli(ea, ei, leo - lri - lrr);
        let mul = |a: &[[f64; 6]; 6], b: &[[f64; 6]; 6]| {
            let mut r = [[0.0; 6]; 6];
            for i in 0..6 {
                for j in 0..6 {
                    r[i][j] = (0..6).map(|k| a[i][k] * b[k][j]).sum();
                }
            }
            r
        };
        let tr = |a: &[[f64; 6]; 6]| {
            let mut r = [[0.0; 6]; 6];
            for i in 0..6 {
                for j in 0..6 {
                    r[i][j] = a[j][i];
                }
            }
            r
        };
        let t = mul(&bm, &qm);
        let expected = mul(&tr(&t), &mul(&keb, &t));
        let kmax = expected
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..6 {
            for j in 0..6 {
                assert!(
                    (kt[i][j] - expected[i][j]).abs() < 1e-10 * kmax,
                    "K[{i}][{j}] {} vs {}",
                    kt[i][j],
                    expected[i][j]
                );
            }
        }
    }
}

/// The printed eq. (7) violates moment equilibrium; the gradient form does not.
/// Small deformation of an element along X: the kernel's moments equal
/// `g_θ + g_v·(L_eo − L_rr)` and `−g_θ + g_v·L_rr`, the printed ones leave a
/// resultant moment `−g_v·(2·L_eo − L_rre)` about node i.
#[test]
fn printed_eq7_fails_moment_equilibrium_gradient_form_holds() {
    let p = ElementProps::new(0.2, 0.05, 0.04, 1.8e7, 13.5, 0.72, 0.0, 0.0);
    let eps = 1e-7;
    let q = [0.0, 0.0, 0.0, p.leo, eps, 0.5 * eps];
    let k = kinematics(&p, &q);
    let g = p.local_forces(&k.d);
    let mut f = [0.0; 6];
    elastic_forces(&p, &q, &mut f);
    let tol = 1e-9 * g[1].abs().max(g[2].abs());
    assert!((f[2] - (g[2] + g[1] * (p.leo - p.lrr))).abs() < tol);
    assert!((f[5] - (-g[2] + g[1] * p.lrr)).abs() < tol);
    // resultant moment about node i with the kernel's forces: zero
    let kernel = f[2] + f[5] + p.leo * f[4];
    assert!(kernel.abs() < tol);
    // with the printed eq. (7)
    let mi = -p.kb2 * k.d[1] + p.kb3 * k.d[2] - g[1] * p.lrr;
    let mj = -mi - g[1] * (p.leo - p.lrr);
    let printed = mi + mj + p.leo * f[4];
    assert!((printed - (-g[1] * (2.0 * p.leo - p.lrr))).abs() < tol);
    assert!(printed.abs() > 1e3 * tol);
}

#[test]
fn global_mass_is_the_rotated_consistent_mass() {
    let mut rng = Rng::new(8);
    for _ in 0..50 {
        let p = random_props(&mut rng);
        let th = rng.range(-4.0, 4.0);
        let (c, s) = (th.cos(), th.sin());
        let me = local_mass(&p);
        let mut r = [[0.0; 6]; 6];
        for blk in [0, 3] {
            r[blk][blk] = c;
            r[blk][blk + 1] = s;
            r[blk + 1][blk] = -s;
            r[blk + 1][blk + 1] = c;
            r[blk + 2][blk + 2] = 1.0;
        }
        let got = global_mass(&me, c, s);
        for i in 0..6 {
            for j in 0..6 {
                let want: f64 = (0..6)
                    .map(|k| (0..6).map(|l| r[k][i] * me[k][l] * r[l][j]).sum::<f64>())
                    .sum();
                assert!(
                    (got[i][j] - want).abs() < 1e-15 * (1.0 + want.abs()),
                    "m[{i}][{j}] {} vs {want}",
                    got[i][j]
                );
            }
        }
    }
}

#[test]
fn consistent_mass_has_the_element_mass_for_any_orientation() {
    let mut rng = Rng::new(6);
    for _ in 0..50 {
        let p = random_props(&mut rng);
        let th = rng.range(-4.0, 4.0);
        let m = global_mass(&local_mass(&p), th.cos(), th.sin());
        let (vx, vy) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let v = [vx, vy, 0.0, vx, vy, 0.0];
        let e: f64 = (0..6)
            .map(|a| (0..6).map(|b| v[a] * m[a][b] * v[b]).sum::<f64>())
            .sum();
        let expected = p.rho * p.leo * (vx * vx + vy * vy);
        assert!((e - expected).abs() < 1e-12 * expected);
        for a in 0..6 {
            for b in 0..6 {
                assert!((m[a][b] - m[b][a]).abs() < 1e-15);
            }
        }
    }
    // eq. (3) against the textbook consistent mass: axial ρL/6·[2, 1; 1, 2],
    // bending ρL/420·[156, 22L, 54, −13L; 22L, 4L², 13L, −3L²; …]
    let p = ElementProps::new(0.25, 0.0, 0.0, 1.0, 1.0, 2.0, 0.0, 0.0);
    let m = local_mass(&p);
    let (rl, l) = (p.rho * p.leo, p.leo);
    let ax = [[2.0, 1.0], [1.0, 2.0]];
    let bend = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ];
    let (u, b) = ([0usize, 3], [1usize, 2, 4, 5]);
    for r in 0..6 {
        for c in 0..6 {
            let want = match (
                u.iter().position(|&x| x == r),
                u.iter().position(|&x| x == c),
            ) {
                (Some(i), Some(j)) => rl / 6.0 * ax[i][j],
                (None, None) => {
                    let (i, j) = (
                        b.iter().position(|&x| x == r).unwrap(),
                        b.iter().position(|&x| x == c).unwrap(),
                    );
                    rl / 420.0 * bend[i][j]
                }
                _ => 0.0,
            };
            assert!(
                (m[r][c] - want).abs() < 1e-15,
                "m[{r}][{c}] = {} vs {want}",
                m[r][c]
            );
        }
    }
}

#[test]
fn stiffness_damping_is_beta_times_stiffness_on_the_deformation_rate() {
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let p = random_props(&mut rng);
        let q = random_deformed(&mut rng, &p);
        let qd: [f64; 6] = std::array::from_fn(|_| rng.range(-1.0, 1.0));
        // deformation rate equals the finite-difference time derivative of d along q + s·qd
        let k = kinematics(&p, &q);
        let dd = deformation_rate(&k, &qd);
        let h = 1e-6;
        let qp: [f64; 6] = std::array::from_fn(|i| q[i] + h * qd[i]);
        let qm: [f64; 6] = std::array::from_fn(|i| q[i] - h * qd[i]);
        let (dp, dm) = (kinematics(&p, &qp).d, kinematics(&p, &qm).d);
        for r in 0..3 {
            let fd = (dp[r] - dm[r]) / (2.0 * h);
            assert!(
                (fd - dd[r]).abs() < 1e-7 * (1.0 + fd.abs()),
                "eq. 11 row {r}: {} vs {fd}",
                dd[r]
            );
        }
        // damping force = elastic force of the deformation d + β·ḋ, power ≥ 0
        let mut f = [0.0; 6];
        let (_, pw) = stiffness_and_damping_forces(&p, &k, &qd, &mut f);
        let mut fe = [0.0; 6];
        elastic_forces(&p, &q, &mut fe);
        let fdamp: [f64; 6] = std::array::from_fn(|i| f[i] - fe[i]);
        let power: f64 = -(0..6).map(|i| fdamp[i] * qd[i]).sum::<f64>();
        assert!(pw >= 0.0);
        assert!(
            (power - pw).abs() < 1e-9 * (1.0 + pw.abs()),
            "dissipated power {pw} vs −f·q̇ {power}"
        );
    }
}

#[test]
fn mass_derivative_form_is_the_angle_derivative_of_the_rotated_mass() {
    let mut rng = Rng::new(9);
    for _ in 0..50 {
        let p = random_props(&mut rng);
        let me = local_mass(&p);
        let th = rng.range(-4.0, 4.0);
        let qd: [f64; 6] = std::array::from_fn(|_| rng.range(-1.0, 1.0));
        let form = |t: f64| {
            let m = global_mass(&me, t.cos(), t.sin());
            (0..6)
                .map(|a| (0..6).map(|b| qd[a] * m[a][b] * qd[b]).sum::<f64>())
                .sum::<f64>()
        };
        let h = 1e-6;
        let fd = (form(th + h) - form(th - h)) / (2.0 * h);
        let got = mass_derivative_form(&me, th.cos(), th.sin(), &qd);
        assert!((fd - got).abs() < 1e-8 * p.rho * p.leo, "{got} vs fd {fd}");
    }
}

/// The fused stage kernel equals the separate kernels (each checked above
/// against finite differences and statics): elastic + β + α forces,
/// dissipated power and the neglected-inertia power, for random deformed
/// states and velocities, with and without α.
#[test]
fn fused_stage_kernel_equals_the_separate_kernels() {
    let mut rng = Rng::new(31);
    for k in 0..200 {
        let mut p = random_props(&mut rng);
        p.alpha = if k % 2 == 0 {
            0.0
        } else {
            rng.range(0.01, 5.0)
        };
        let me = local_mass(&p);
        let q = random_deformed(&mut rng, &p);
        let qd: [f64; 6] = std::array::from_fn(|_| rng.range(-2.0, 2.0));
        let (si, ci) = q[2].sin_cos();
        let (sj, cj) = q[5].sin_cos();
        let got = stage_terms(&p, &me, &q, &qd, (ci, si), (cj, sj));
        let m = global_mass(&me, ci, si);
        let kin = kinematics_sc(&p, &q, ci, si, cj, sj);
        let mut f = [0.0; 6];
        let (_, mut pd) = stiffness_and_damping_forces(&p, &kin, &qd, &mut f);
        for a in 0..6 {
            let mv: f64 = (0..6).map(|b| m[a][b] * qd[b]).sum();
            f[a] -= p.alpha * mv;
            pd += p.alpha * qd[a] * mv;
        }
        let pn = 0.5 * qd[2] * mass_derivative_form(&me, ci, si, &qd);
        let fscale = f.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        for a in 0..6 {
            assert!(
                (got.force[a] - f[a]).abs() < 1e-12 * fscale,
                "force {a}: {} vs {}",
                got.force[a],
                f[a]
            );
        }
        assert!(
            (got.dissipated - pd).abs() < 1e-12 * pd.abs().max(1e-6),
            "{} vs {pd}",
            got.dissipated
        );
        assert!(
            (got.neglected - pn).abs() < 1e-12 * p.rho * p.leo * 16.0,
            "{} vs {pn}",
            got.neglected
        );
    }
}

/// The two-lane force kernel is bit-identical to the scalar one, lane by
/// lane, for random elements, states and velocities (and an odd last element
/// paired with itself).
#[test]
fn two_lane_kernel_is_bit_identical_to_the_scalar_kernel() {
    use flexlink_solver::lanes::{pair_terms, ElementPair, F2};
    let mut rng = Rng::new(41);
    for n in [1usize, 2, 3, 5] {
        let props: Vec<ElementProps> = (0..n)
            .map(|k| {
                let mut p = random_props(&mut rng);
                p.alpha = if k % 2 == 0 {
                    0.0
                } else {
                    rng.range(0.01, 5.0)
                };
                p
            })
            .collect();
        let masses: Vec<[[f64; 6]; 6]> = props.iter().map(local_mass).collect();
        let elements: Vec<(usize, usize, ElementProps)> =
            (0..n).map(|k| (2 * k, 2 * k + 1, props[k])).collect();
        let pairs = ElementPair::build(&elements, &masses);
        // every element once, in order, each pair of one strain measure
        let order: Vec<u32> = pairs
            .iter()
            .flat_map(|p| p.element[..p.count].to_vec())
            .collect();
        assert_eq!(order, (0..n as u32).collect::<Vec<_>>());
        for p in &pairs {
            assert!(p
                .element
                .iter()
                .all(|&e| props[e as usize].strain == p.strain));
        }
        let qs: Vec<[f64; 6]> = props.iter().map(|p| random_deformed(&mut rng, p)).collect();
        let qds: Vec<[f64; 6]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.range(-2.0, 2.0)))
            .collect();
        for pair in &pairs {
            let e = pair.element.map(|e| e as usize);
            let q: [F2; 6] = std::array::from_fn(|a| F2([qs[e[0]][a], qs[e[1]][a]]));
            let qd: [F2; 6] = std::array::from_fn(|a| F2([qds[e[0]][a], qds[e[1]][a]]));
            let sc = |a: usize| {
                let v = e.map(|k| qs[k][a].sin_cos());
                (F2([v[0].1, v[1].1]), F2([v[0].0, v[1].0]))
            };
            let got = pair_terms(pair, &q, &qd, sc(2), sc(5));
            for l in 0..pair.count {
                let k = e[l];
                let (si, ci) = qs[k][2].sin_cos();
                let (sj, cj) = qs[k][5].sin_cos();
                let want = stage_terms(&props[k], &masses[k], &qs[k], &qds[k], (ci, si), (cj, sj));
                for a in 0..6 {
                    assert_eq!(
                        got.force[a].0[l].to_bits(),
                        want.force[a].to_bits(),
                        "force {a}"
                    );
                }
                assert_eq!(got.dissipated.0[l].to_bits(), want.dissipated.to_bits());
                assert_eq!(got.neglected.0[l].to_bits(), want.neglected.to_bits());
            }
        }
    }
}

/// The chord measure's Jacobian and second derivatives are those of its map
/// (central differences), at large deformations.
#[test]
fn chord_map_derivatives_are_its_finite_differences() {
    let mut rng = Rng::new(51);
    for _ in 0..100 {
        let lf = rng.range(0.05, 0.4);
        let d = [
            rng.range(-0.2, 0.2) * lf,
            rng.range(-0.3, 0.3) * lf,
            rng.range(-0.8, 0.8),
        ];
        let (_, phi) = chord_map(lf, &d);
        let hess = chord_hessian(lf, &d);
        for c in 0..3 {
            let h = 1e-6 * if c == 2 { 1.0 } else { lf };
            let (mut dp, mut dm) = (d, d);
            dp[c] += h;
            dm[c] -= h;
            let ((fp, jp), (fm, jm)) = (chord_map(lf, &dp), chord_map(lf, &dm));
            for r in 0..3 {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                assert!(
                    (fd - phi[r][c]).abs() < 1e-8,
                    "Φ[{r}][{c}] {} vs {fd}",
                    phi[r][c]
                );
            }
            for s in 0..2 {
                for b in 0..3 {
                    let fd = (jp[s][b] - jm[s][b]) / (2.0 * h);
                    let scale = 1.0 / lf;
                    assert!(
                        (fd - hess[s][b][c]).abs() < 1e-6 * scale,
                        "∂²φ{s}/∂d{b}∂d{c} {} vs {fd}",
                        hess[s][b][c]
                    );
                }
            }
        }
    }
}

/// At rest the chord measure is eq. (6)'s to first order (`φ(0) = 0`,
/// `Φ = I`), so the tangent stiffness of an undeformed element, and with it
/// every frequency at rest, is the same for both.
#[test]
fn chord_measure_equals_eq6_at_rest() {
    let mut rng = Rng::new(52);
    for _ in 0..50 {
        let p = random_props_of(&mut rng);
        let c = p.with_strain(AxialStrain::Chord);
        let q = rigid_config(
            &p,
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-3.0, 3.0),
        );
        let (kp, kc) = (tangent_stiffness(&p, &q), tangent_stiffness(&c, &q));
        let kmax = kp.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for a in 0..6 {
            for b in 0..6 {
                assert!((kp[a][b] - kc[a][b]).abs() < 1e-9 * kmax, "K[{a}][{b}]");
            }
        }
    }
}

/// Under a tension N (a uniform stretch, no rigid zones), the chord element's
/// tangent on node j's transverse displacement and rotation (node i clamped)
/// is the Euler–Bernoulli bending stiffness plus the cubic beam's consistent
/// geometric stiffness `N/(30·L)·[36, −3L; −3L, 4L²]` (textbook, e.g.
/// Przemieniecki), i.e. `½·N·∫v′²`; eq. (6)'s has a geometric term that
/// differs (the rotation of node i's axes relative to the chord relieves the
/// strain). Both measured from the tangent minus the unstretched tangent.
#[test]
fn chord_measure_under_tension_has_the_consistent_geometric_stiffness() {
    let (l, ea, ei) = (0.2, 1.8e9, 13.5);
    let base = ElementProps::new(l, 0.0, 0.0, ea, ei, 0.72, 0.0, 0.0);
    let stretch = 1e-6 * l;
    let n = ea / l * stretch;
    let (rest, taut) = (
        [0.0, 0.0, 0.0, l, 0.0, 0.0],
        [0.0, 0.0, 0.0, l + stretch, 0.0, 0.0],
    );
    let geometric = |p: &ElementProps| {
        let (k0, k1) = (tangent_stiffness(p, &rest), tangent_stiffness(p, &taut));
        [
            [k1[4][4] - k0[4][4], k1[4][5] - k0[4][5]],
            [k1[5][4] - k0[5][4], k1[5][5] - k0[5][5]],
        ]
    };
    // the axes of node j's transverse displacement and rotation stay those of
    // the unstretched element, so the chord's length l + stretch enters the
    // textbook matrix
    let lt = l + stretch;
    let want = [
        [36.0 * n / (30.0 * lt), -3.0 * n / 30.0],
        [-3.0 * n / 30.0, 4.0 * n * lt / 30.0],
    ];
    let chord = geometric(&base.with_strain(AxialStrain::Chord));
    // the bending stiffness itself changes with the stretched chord (the
    // chord's angle is dv/(L + stretch)), by 1e-6 of itself here: at most
    // 1.1e-5 of the geometric term
    for (a, b) in [(0, 0), (0, 1), (1, 1)] {
        assert!(
            (chord[a][b] - want[a][b]).abs() < 1e-4 * want[a][b].abs(),
            "chord K_G[{a}][{b}] = {} vs {}",
            chord[a][b],
            want[a][b]
        );
    }
    let paper = geometric(&base);
    assert!(
        (paper[1][1] - want[1][1]).abs() > 0.5 * want[1][1].abs(),
        "eq. (6) has the consistent rotational geometric stiffness: {} vs {}",
        paper[1][1],
        want[1][1]
    );
}
