//! The inner loop allocates nothing: a landing's heap allocations are its
//! setup's (monitor, result), the same whatever number of steps it runs.
//! Counted by a global allocator on this test's own thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use envelope::campaign::{Campaign, Overrides};
use envelope::config::Document;
use envelope::landing::{simulate_in, Workspace};
use envelope::Model;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: no count while the thread's locals are torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// Allocations and steps of one landing of `model` in `ws`.
fn landing(model: &Model, ws: &mut Workspace) -> (u64, u64) {
    let before = ALLOCATIONS.with(Cell::get);
    let r = simulate_in(model, ws);
    (ALLOCATIONS.with(Cell::get) - before, r.steps)
}

/// A landing cut short after `short_s` allocates as much as the whole one.
fn allocations_do_not_grow_with_steps(name: &str, model: &Model, short_s: f64) {
    let mut ws = Workspace::for_model(model);
    landing(model, &mut ws);
    let mut short = model.clone();
    short.sim.max_time_s = short_s;
    let (whole, whole_steps) = landing(model, &mut ws);
    let (cut, cut_steps) = landing(&short, &mut ws);
    assert!(
        whole_steps > 4 * cut_steps && cut_steps > 10,
        "{name}: {whole_steps} against {cut_steps} steps"
    );
    assert_eq!(
        whole, cut,
        "{name}: {whole} allocations in {whole_steps} steps, {cut} in {cut_steps}"
    );
}

#[test]
fn a_landing_allocates_nothing_per_step() {
    // The nominal landing on the plane, with its flexible body, and
    // dispersed landings on their own rocks, then craters.
    for config in ["configs/mars.toml", "configs/mars-flexible.toml"] {
        let (_, model) = envelope::load_model(Path::new(config), &[]).unwrap();
        allocations_do_not_grow_with_steps(config, &model, 0.2);
    }
    let doc = Document::load(Path::new("configs/mars.toml")).unwrap();
    let campaign = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let mut on_rocks = 0;
    for i in 0..40 {
        let model = campaign.case_model(i).0.unwrap();
        if model.terrain.rocks.is_empty() {
            continue;
        }
        allocations_do_not_grow_with_steps(&format!("mars case {i}"), &model, 0.1);
        on_rocks += 1;
        if on_rocks == 5 {
            break;
        }
    }
    assert_eq!(on_rocks, 5, "five of the first 40 mars cases land on rocks");
    // The LM among its craters (the clearance watch lists those near it).
    let doc = Document::load(Path::new("configs/apollo-lm-beyond.toml")).unwrap();
    let campaign = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let among_craters = (0..40)
        .map(|i| (i, campaign.case_model(i).0.unwrap()))
        .filter(|(_, m)| !m.terrain.craters.is_empty())
        .take(2)
        .map(|(i, m)| {
            allocations_do_not_grow_with_steps(&format!("apollo-lm-beyond case {i}"), &m, 0.1)
        })
        .count();
    assert_eq!(
        among_craters, 2,
        "two of the first 40 apollo-lm-beyond cases land among craters"
    );
}
