//! `io::svg_plot` heat maps: cells land on the pixels their edges say, equal colours along
//! a row merge, the outline follows the mask's changes, the colour bar and category legend
//! are drawn, bad data are refused, and line panels still work beside heat maps.

use fluxmap::io::formats::svg_plot::{Axis, Figure, HeatMap, Palette, PlotError, Series, Style};

fn heat(values: Vec<f64>, palette: Palette) -> HeatMap {
    // 3 × 2 cells with centres x = 0, 1, 2 and y = 10, 20: edges x −0.5..2.5, y 5..25.
    HeatMap::new(
        "h",
        Axis::new("x (m)"),
        Axis::new("y (m)"),
        vec![0.0, 1.0, 2.0],
        vec![10.0, 20.0],
        values,
        palette,
        "v (1)",
    )
}

fn rects<'a>(doc: &'a roxmltree::Document, class: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .find(|n| n.attribute("class") == Some(class))
        .unwrap_or_else(|| panic!("no {class}"))
        .children()
        .filter(|n| n.has_tag_name("rect"))
        .collect()
}

fn num(n: &roxmltree::Node, a: &str) -> f64 {
    n.attribute(a).unwrap().parse().unwrap()
}

#[test]
fn cells_cover_their_edges_and_equal_colours_merge() {
    // Row y = 10: [−2, −2, 2] → two runs; row y = 20: NaN, 0, 0 → grey, then one white run.
    let h = heat(
        vec![-2.0, -2.0, 2.0, f64::NAN, 0.0, 0.0],
        Palette::Diverging {
            lo: -2.0,
            mid: 0.0,
            hi: 2.0,
        },
    )
    .with_outline(vec![true, true, false, false, true, true]);
    let fig = Figure::new("f", vec![], 1).with_heat_maps(vec![h]);
    let frames = fig.layout().unwrap();
    let f = &frames[0];
    assert_eq!(f.x_range, (-0.5, 2.5));
    assert_eq!(f.y_range, (5.0, 25.0));
    let svg = fig.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let cells = rects(&doc, "cells");
    assert_eq!(cells.len(), 4);
    let fills: Vec<&str> = cells.iter().map(|c| c.attribute("fill").unwrap()).collect();
    assert_eq!(fills, ["#2166ac", "#b2182b", "#bdbdbd", "#f7f7f7"]);
    // First run: x from −0.5 to 1.5, y from 5 to 15.
    let (x0, y_top) = f.px(-0.5, 15.0);
    let (x1, y_bottom) = f.px(1.5, 5.0);
    let c = &cells[0];
    assert!((num(c, "x") - x0).abs() < 0.006 && (num(c, "y") - y_top).abs() < 0.006);
    assert!((num(c, "width") - (x1 - x0)).abs() < 0.011);
    assert!((num(c, "height") - (y_bottom - y_top)).abs() < 0.011);
    let d = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("outline"))
        .unwrap()
        .attribute("d")
        .unwrap();
    // Changes: row 0 x1|x2; row 1 x0|x1; vertical at x0 (T/F) and x2 (F/T): 4 segments.
    assert_eq!(d.matches('M').count(), 4);
    // The colour bar: 65 bands plus its frame.
    assert_eq!(rects(&doc, "colour-bar").len(), 66);
    let labels: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("bar-tick"))
        .map(|n| n.text().unwrap())
        .collect();
    assert_eq!(labels.first(), Some(&"\u{2212}2"));
    assert_eq!(labels.last(), Some(&"2"));
}

#[test]
fn categories_get_series_colours_and_a_legend() {
    let h = heat(
        vec![0.0, 1.0, 1.0, 2.0, 7.0, 0.5],
        Palette::Categories(vec!["a".into(), "b".into(), "c".into()]),
    );
    let line = fluxmap::io::formats::svg_plot::Panel {
        title: "line".into(),
        x: Axis::new("x"),
        y: Axis::new("y"),
        series: vec![Series::new("s", vec![(0.0, 0.0), (1.0, 1.0)], Style::Line)],
    };
    let fig = Figure::new("f", vec![line], 2).with_heat_maps(vec![h]);
    assert_eq!(fig.layout().unwrap().len(), 2);
    let svg = fig.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let fills: Vec<&str> = rects(&doc, "cells")
        .iter()
        .map(|c| c.attribute("fill").unwrap())
        .collect();
    // 7 and 0.5 are not categories: no data (grey), merged into one run.
    assert_eq!(fills, ["#0072b2", "#d55e00", "#009e73", "#bdbdbd"]);
    let legend: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("legend"))
        .flat_map(|g| g.children().filter(|n| n.has_tag_name("text")))
        .map(|n| n.text().unwrap())
        .collect();
    assert_eq!(legend, ["s", "a", "b", "c"]);
}

#[test]
fn inconsistent_heat_maps_are_refused_and_nothing_is_written() {
    let seq = Palette::Sequential { lo: 0.0, hi: 1.0 };
    let bad = |h: HeatMap| {
        Figure::new("f", vec![], 1)
            .with_heat_maps(vec![h])
            .layout()
            .unwrap_err()
    };
    let e = bad(heat(vec![0.0; 5], seq.clone()));
    assert!(matches!(e, PlotError::BadHeatMap { .. }), "{e}");
    assert!(e.to_string().contains("5 values for 6 cells"), "{e}");
    let mut h = heat(vec![0.0; 6], seq.clone());
    h.x_centres = vec![0.0, 2.0, 1.0];
    assert!(bad(h).to_string().contains("strictly increasing"));
    let e = bad(heat(vec![0.0; 6], Palette::Sequential { lo: 1.0, hi: 1.0 }));
    assert!(e.to_string().contains("palette"), "{e}");
    let e = bad(heat(vec![0.0; 6], seq).with_outline(vec![true; 2]));
    assert!(e.to_string().contains("outline mask of 2"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.svg");
    let fig = Figure::new("f", vec![], 1)
        .with_heat_maps(vec![heat(vec![0.0; 4], Palette::Categories(vec![]))]);
    assert!(fig.write(&path).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
