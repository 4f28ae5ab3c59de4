//! Appearance-based orientation coding of four synthetic parts (paper §5).
//!
//! For each part — a square with a hole, a 3-hole slat, an L and a bolt
//! seen from above — it renders 72 silhouettes at 5° steps, cropped around
//! the centroid (Fig. 9), trains an eigenspace, searches the coding of
//! §5.5, prints what it chose and how well views between the training
//! angles decode, and draws the PC1–PC2–PC3 manifold (Fig. 5) and the atan2
//! graphs of the coded pairs (Fig. 6, 8) as PNG under
//! `out/orientation_coding/`.
//!
//! ```text
//! cargo run --release --example orientation_coding --no-default-features
//! ```

#[path = "support/chart.rs"]
mod chart;
#[path = "../tests/common/shapes.rs"]
mod shapes;

use anyhow::Result;
use chart::save_chart;
use eyeinhand::eigen::{
    Coding, CodingConfig, Eigenspace, EigenspaceConfig, OrientationCoding, PairPeriod,
};
use plotters::prelude::*;
use shapes::{Camera, Shape};
use std::path::Path;

const VIEWS: usize = 72;

fn main() -> Result<()> {
    let out = Path::new("out/orientation_coding");
    std::fs::create_dir_all(out)?;
    let camera = Camera::new(64);
    let angles = shapes::turn(VIEWS);
    for shape in Shape::ALL {
        let views: Vec<_> = angles.iter().map(|&a| camera.mask(shape, a)).collect();
        // Symmetric parts repeat views exactly: accept the duplicates.
        let config = EigenspaceConfig {
            components: 8,
            allow_duplicates: true,
            ..Default::default()
        };
        let space = Eigenspace::train(&views, &config)?;
        let projections = views
            .iter()
            .map(|v| space.project(v))
            .collect::<Result<Vec<_>, _>>()?;
        let coding = OrientationCoding::search(&projections, &angles, &CodingConfig::default())?;

        println!("{}:", shape.name());
        let ratio = space.explained_variance_ratio();
        println!(
            "  explained variance of PC1..PC8: {}",
            ratio
                .iter()
                .map(|r| format!("{:.3}", r))
                .collect::<Vec<_>>()
                .join(" ")
        );
        let circular: Vec<String> = coding
            .pairs()
            .iter()
            .filter_map(|p| {
                p.period
                    .map(|n| format!("({},{})→{n}", p.first + 1, p.second + 1))
            })
            .collect();
        println!("  pairs with circular structure: {}", circular.join(" "));
        println!("  symmetry order: {}", coding.symmetry());
        println!("  coding: {}", describe(coding.coding()));

        let mut errors: Vec<f64> = angles
            .iter()
            .map(|&a| {
                let truth = a + 2.5f64.to_radians();
                let p = space.project(&camera.mask(shape, truth))?;
                let e = coding.decode(&p)?;
                let d = (e.angle - truth).rem_euclid(e.modulo);
                Ok(d.min(e.modulo - d).to_degrees())
            })
            .collect::<Result<_>>()?;
        errors.sort_by(f64::total_cmp);
        println!(
            "  decoding views between the training angles: median {:.2}°, max {:.2}° (modulo {:.0}°)",
            errors[errors.len() / 2],
            errors[errors.len() - 1],
            coding.modulo().to_degrees()
        );

        let slug = shape.name().replace(' ', "_");
        draw_manifold(
            &out.join(format!("{slug}_manifold.png")),
            shape,
            &projections,
        )?;
        draw_atan2(
            &out.join(format!("{slug}_atan2.png")),
            shape,
            &coding,
            &projections,
        )?;
    }
    println!("plots in {}", out.display());
    Ok(())
}

fn describe(coding: &Coding) -> String {
    let pair = |p: &PairPeriod| {
        format!(
            "atan2(PC{}, PC{}) with {} period(s)",
            p.second + 1,
            p.first + 1,
            p.period.unwrap_or(0)
        )
    };
    match coding {
        Coding::SinglePair(p) => format!("single pair {}", pair(p)),
        Coding::CoprimePairs(a, b) => format!("coprime pairs {} and {}", pair(a), pair(b)),
        Coding::FirstComponents(l) => format!("the first {l} PCs"),
    }
}

/// Fig. 5: the closed manifold of the rotation in PC1–PC2–PC3.
fn draw_manifold(path: &Path, shape: Shape, projections: &[Vec<f64>]) -> Result<()> {
    save_chart(path, (640, 560), |root| {
        root.fill(&WHITE)?;
        let extent = projections
            .iter()
            .flat_map(|p| p[..3].iter())
            .fold(0.0f64, |m, v| m.max(v.abs()))
            * 1.05;
        let range = -extent..extent;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{}: PC1-PC2-PC3", shape.name()), ("sans-serif", 22))
            .margin(10)
            .build_cartesian_3d(range.clone(), range.clone(), range)?;
        chart.with_projection(|mut pb| {
            pb.yaw = 0.6;
            pb.pitch = 0.4;
            pb.scale = 0.85;
            pb.into_matrix()
        });
        chart.configure_axes().draw()?;
        let closed = projections.iter().chain(projections.first());
        chart.draw_series(LineSeries::new(closed.map(|p| (p[0], p[2], p[1])), &BLUE))?;
        chart.draw_series(
            projections
                .iter()
                .map(|p| Circle::new((p[0], p[2], p[1]), 2, BLUE.filled())),
        )?;
        Ok(())
    })
}

/// Fig. 6 and 8: the atan2 graphs of PC1–PC2 and of the coded pairs over
/// the rotation.
fn draw_atan2(
    path: &Path,
    shape: Shape,
    coding: &OrientationCoding,
    projections: &[Vec<f64>],
) -> Result<()> {
    save_chart(path, (800, 420), |root| {
        root.fill(&WHITE)?;
        let pi = std::f64::consts::PI;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{}: atan2 graphs", shape.name()),
                ("sans-serif", 22),
            )
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..360.0, -pi..pi)?;
        chart
            .configure_mesh()
            .x_desc("view angle [°]")
            .y_desc("atan2 [rad]")
            .draw()?;
        let mut pairs = vec![PairPeriod {
            first: 0,
            second: 1,
            period: coding.pairs()[0].period,
        }];
        match coding.coding() {
            Coding::SinglePair(p) => pairs.push(*p),
            Coding::CoprimePairs(a, b) => pairs.extend([*a, *b]),
            Coding::FirstComponents(_) => {}
        }
        pairs.dedup_by_key(|p| (p.first, p.second));
        let colours = [RGBColor(120, 120, 120), RED, RGBColor(0, 140, 0)];
        for (pair, colour) in pairs.iter().zip(colours) {
            let points: Vec<(f64, f64)> = projections
                .iter()
                .enumerate()
                .map(|(v, p)| {
                    (
                        360.0 * v as f64 / projections.len() as f64,
                        p[pair.second].atan2(p[pair.first]),
                    )
                })
                .collect();
            chart
                .draw_series(points.iter().map(|&q| Circle::new(q, 3, colour.filled())))?
                .label(format!(
                    "PC{}/PC{}: {} period(s)",
                    pair.second + 1,
                    pair.first + 1,
                    pair.period.map_or("no".into(), |n| n.to_string())
                ))
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}
