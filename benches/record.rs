//! What recording costs: one control cycle on the simulated cell (grab,
//! silhouette, features, move) without and with a [`Recorder`] writing
//! the image, the silhouette, the state, the motion and the transforms.
//! The recorder writes to a sink that keeps no bytes, so the figure is the
//! encoding and compression, not the disk.
//!
//! `cargo bench --bench record -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use eyeinhand::nalgebra::{Isometry3, Vector3};
use eyeinhand::prelude::*;
use eyeinhand::record::{RecordConfig, Recorder};
use eyeinhand::servo::{Cycle, Observer, State};
use eyeinhand::sim::render::{RenderConfig, Renderer};
use eyeinhand::sim::{Cell, Scenario, Testbed, Truth, parts::catalogue};
use std::io::{Seek, SeekFrom, Write};

/// A `Write + Seek` that counts and forgets.
#[derive(Default)]
struct Discard {
    pos: u64,
    len: u64,
}

impl Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.pos += buf.len() as u64;
        self.len = self.len.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Discard {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.pos = match to {
            SeekFrom::Start(p) => p,
            SeekFrom::End(d) => self.len.saturating_add_signed(d),
            SeekFrom::Current(d) => self.pos.saturating_add_signed(d),
        };
        Ok(self.pos)
    }
}

fn cell() -> Cell {
    let scenario = Scenario::builder()
        .parts(vec![catalogue()[6].clone()])
        .seed(3)
        .build()
        .expect("scenario");
    let mut cell = Cell::new(
        Testbed::new(scenario).expect("testbed"),
        Renderer::new(RenderConfig::default()).expect("renderer"),
    );
    let start = Isometry3::new(Vector3::new(0.0, 0.0, -0.05), Vector3::zeros());
    Truth::place_tool(cell.testbed_mut(), &start).expect("place");
    cell
}

/// One cycle: grab, silhouette, state, and a motion that alternates
/// between two poses so that the arm stays where it is on the whole.
fn cycle(
    cell: &mut Cell,
    pre: &Preprocessor,
    index: usize,
    recorder: Option<&mut Recorder<Discard>>,
) {
    let image = cell.grab().expect("grab");
    let mask = pre.silhouette(&image).expect("silhouette");
    let state = pre.features(&mask).map(|f| State {
        centroid: f.centroid,
        area: f.area,
        orientation: f.orientation.unwrap_or(0.0),
        touches_border: false,
    });
    let sign = if index.is_multiple_of(2) { 1.0 } else { -1.0 };
    let motion = Dof::Tx.motion(sign * 5e-4);
    if let Some(r) = recorder {
        r.cycle(&Cycle {
            index,
            image: &image,
            silhouette: &mask,
            state: state.as_ref(),
            motion: Some(&motion),
        });
        r.testbed(cell.testbed()).expect("record");
    }
    cell.move_tool(&motion).expect("move");
}

fn bench(c: &mut Criterion) {
    let pre = Preprocessor::default();
    let mut g = c.benchmark_group("control cycle 320x240");
    let mut plain = cell();
    let mut i = 0;
    g.bench_function("without recorder", |b| {
        b.iter(|| {
            cycle(&mut plain, &pre, i, None);
            i += 1;
        })
    });
    let mut recorded = cell();
    let mut recorder =
        Recorder::new(Discard::default(), RecordConfig::default()).expect("recorder");
    let mut j = 0;
    g.bench_function("with recorder", |b| {
        b.iter(|| {
            cycle(&mut recorded, &pre, j, Some(&mut recorder));
            j += 1;
        })
    });
    g.finish();
    let summary = recorder.finish_into().expect("finish");
    eprintln!(
        "recorded {} cycles, {} messages, {:.1} kB per cycle after LZ4",
        summary.0.cycles,
        summary.0.messages,
        summary.1.len as f64 / summary.0.cycles.max(1) as f64 / 1e3
    );

    // The recorder's own share, alone: one cycle's messages.
    let mut cell = cell();
    let image = cell.grab().expect("grab");
    let mask = pre.silhouette(&image).expect("silhouette");
    let mut recorder =
        Recorder::new(Discard::default(), RecordConfig::default()).expect("recorder");
    let motion = Dof::Tx.motion(1e-3);
    let mut k = 0;
    c.bench_function("recorder alone, one cycle", |b| {
        b.iter(|| {
            recorder.cycle(&Cycle {
                index: k,
                image: &image,
                silhouette: &mask,
                state: None,
                motion: Some(&motion),
            });
            recorder.testbed(cell.testbed()).expect("record");
            k += 1;
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
