//! Load profiles and frames against hand-computed values.

use flexlink_solver::model::NodalLoad;
use flexlink_solver::scenario::{Frame, Profile};

#[test]
fn profiles_take_their_defined_values() {
    assert_eq!(Profile::Constant.eval(-3.0), 1.0);
    let s = Profile::Step { t0: 0.2 };
    assert_eq!((s.eval(0.1999), s.eval(0.2), s.eval(5.0)), (0.0, 1.0, 1.0));
    let r = Profile::Ramp { t0: 1.0, t1: 3.0 };
    assert_eq!(
        (r.eval(0.0), r.eval(1.5), r.eval(2.0), r.eval(9.0)),
        (0.0, 0.25, 0.5, 1.0)
    );
    let t = Profile::Table {
        t: vec![0.0, 1.0, 3.0],
        value: vec![2.0, 4.0, -2.0],
    };
    assert_eq!(
        (
            t.eval(-1.0),
            t.eval(0.5),
            t.eval(1.0),
            t.eval(2.0),
            t.eval(4.0)
        ),
        (2.0, 3.0, 4.0, 1.0, -2.0)
    );
    let one = Profile::Table {
        t: vec![0.5],
        value: vec![7.0],
    };
    assert_eq!((one.eval(0.0), one.eval(1.0)), (7.0, 7.0));
}

#[test]
fn link_frame_loads_follow_the_node() {
    let ld = NodalLoad {
        node: 0,
        frame: Frame::Link,
        amplitude: [0.0, 2.0, 0.5],
        profile: Profile::Constant,
        arm: 0.0,
    };
    let th = std::f64::consts::FRAC_PI_2;
    let f = ld.force(0.0, th);
    // a force along the node's local y is along global −x at θ = 90°
    assert!((f[0] + 2.0).abs() < 1e-15 && f[1].abs() < 1e-15 && f[2] == 0.5);
    let g = NodalLoad {
        frame: Frame::Global,
        ..ld.clone()
    }
    .force(0.0, th);
    assert_eq!(g, [0.0, 2.0, 0.5]);
    // at a rigid tip 0.1 m along the node (conventional formulation) the
    // force also turns the node: the moment of r × F, r = 0.1·(cos θ, sin θ)
    let th = 0.3f64;
    let tipped = NodalLoad {
        frame: Frame::Global,
        amplitude: [3.0, 2.0, 0.5],
        arm: 0.1,
        ..ld.clone()
    }
    .force(0.0, th);
    let want = 0.5 + 0.1 * th.cos() * 2.0 - 0.1 * th.sin() * 3.0;
    assert_eq!(&tipped[..2], &[3.0, 2.0]);
    assert!((tipped[2] - want).abs() < 1e-15, "{} vs {want}", tipped[2]);
}
