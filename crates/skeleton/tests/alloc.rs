//! No algorithm allocates after `Data::new` (counting global allocator).
#![allow(unsafe_code)]

use nalgebra::{DVector, Matrix6xX};
use skeleton::sample::Rng;
use skeleton::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    // per thread, so the test harness's own threads do not count
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() -> usize {
    ALLOCS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn algorithms_do_not_allocate() {
    for desc in [
        skeleton::sample::humanoid_random(3),
        skeleton::sample::mixed_random(5, 30),
    ] {
        let model = Model::new(desc).unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1);
        let q = skeleton::sample::random_configuration(&model, &mut rng);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let a = rng.vector(model.nv(), -1.0, 1.0);
        let fext = vec![Force::zero(); model.nbody() + 1];
        let mut j = Matrix6xX::zeros(model.nv());
        let mut qout = q.clone();
        let mut vout = DVector::zeros(model.nv());
        let mut b = a.clone();
        let f = model.frames().len() - 1;
        let before = count();
        for _ in 0..3 {
            forward_kinematics(&model, &mut data, &q).unwrap();
            forward_kinematics_velocity(&model, &mut data, &q, &v).unwrap();
            forward_kinematics_acceleration(&model, &mut data, &q, &v, &a).unwrap();
            rnea(&model, &mut data, &q, &v, &a).unwrap();
            rnea_with_external_forces(&model, &mut data, &q, &v, &a, &fext).unwrap();
            nonlinear_effects(&model, &mut data, &q, &v).unwrap();
            gravity_torques(&model, &mut data, &q).unwrap();
            crba(&model, &mut data, &q).unwrap();
            ldlt_factor(&model, &mut data).unwrap();
            ldlt_solve(&model, &data, &mut b).unwrap();
            aba(&model, &mut data, &q, &v, &a).unwrap();
            aba_with_external_forces(&model, &mut data, &q, &v, &a, &fext).unwrap();
            forward_dynamics(&model, &mut data, &q, &v, &a).unwrap();
            compute_joint_jacobians(&model, &mut data, &q).unwrap();
            frame_jacobian(&model, &data, f, ReferenceFrame::Local, &mut j).unwrap();
            frame_jdot_v(
                &model,
                &mut data,
                f,
                ReferenceFrame::LocalWorldAligned,
                &q,
                &v,
            )
            .unwrap();
            center_of_mass(&model, &mut data, &q).unwrap();
            com_jacobian(&model, &mut data, &q).unwrap();
            kinetic_energy(&model, &mut data, &q, &v).unwrap();
            potential_energy(&model, &mut data, &q).unwrap();
            integrate(&model, &q, &v, 0.01, &mut qout).unwrap();
            difference(&model, &q, &qout, &mut vout).unwrap();
        }
        let after = count();
        // the counter does see allocations
        std::hint::black_box(Vec::<u8>::with_capacity(16));
        assert!(count() > after);
        assert_eq!(after - before, 0, "{} allocations", after - before);
    }
}
