//! `io::svg_plot`: the SVG parses as XML with the expected structure, data land on the
//! pixels their axes say, bad data are refused with an error naming them, and files are
//! written atomically.

use fluxmap::io::formats::svg_plot::{Axis, Figure, PANEL_WIDTH, Panel, PlotError, Series, Style};

fn panel(title: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x: Axis::new("x (m)"),
        y: Axis::new("y (T)"),
        series,
    }
}

fn figure(series: Vec<Series>) -> Figure {
    Figure::new("test", vec![panel("p", series)], 1)
}

/// (cx, cy) of every marker of the series named `name`.
fn markers(doc: &roxmltree::Document, name: &str) -> Vec<(f64, f64)> {
    let g = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("series") && n.attribute("data-name") == Some(name))
        .unwrap_or_else(|| panic!("no series {name}"));
    g.children()
        .filter(|n| n.has_tag_name("circle"))
        .map(|c| {
            let v = |a| c.attribute(a).unwrap().parse::<f64>().unwrap();
            (v("cx"), v("cy"))
        })
        .collect()
}

fn near(a: (f64, f64), b: (f64, f64)) -> bool {
    // Coordinates are written with two decimals.
    (a.0 - b.0).abs() <= 0.006 && (a.1 - b.1).abs() <= 0.006
}

#[test]
fn svg_is_well_formed_with_named_series_escaped_text_and_nice_ticks() {
    let mut p = panel(
        "τ <cover> & \"magnet\"",
        vec![
            Series::new("a < b", vec![(0.0, 1.0), (90.0, -2.0)], Style::Line),
            Series::new("c & d", vec![(180.0, 0.5)], Style::Markers),
            Series::new("e", vec![(270.0, 0.0), (360.0, 3.0)], Style::LineMarkers),
        ],
    );
    p.x = Axis::new("θ (deg)").fixed(0.0, 360.0, 45.0);
    let fig = Figure::new("fig 'one'", vec![p.clone(), p], 2);
    let svg = fig.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed XML");
    let root = doc.root_element();
    assert!(root.has_tag_name(("http://www.w3.org/2000/svg", "svg")));
    let (w, h) = fig.size_px();
    assert_eq!(root.attribute("width").unwrap().parse::<f64>().unwrap(), w);
    assert_eq!(root.attribute("height").unwrap().parse::<f64>().unwrap(), h);
    assert_eq!(w, 2.0 * PANEL_WIDTH);
    let names: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("series"))
        .map(|n| n.attribute("data-name").unwrap())
        .collect();
    assert_eq!(names, ["a < b", "c & d", "e", "a < b", "c & d", "e"]);
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    assert!(texts.contains(&"τ <cover> & \"magnet\""), "{texts:?}");
    assert!(texts.contains(&"fig 'one'"));
    // The legend names each series once per panel.
    assert_eq!(texts.iter().filter(|t| **t == "c & d").count(), 2);
    // Fixed x ticks every 45° over 0…360°, labelled as integers.
    let ticks = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("ticks"))
        .unwrap();
    let labels: Vec<&str> = ticks
        .children()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    for want in ["0", "45", "90", "180", "315", "360"] {
        assert!(labels.contains(&want), "{labels:?}");
    }
    // Markers only where the style asks for them (first panel), lines likewise (both).
    assert!(markers(&doc, "a < b").is_empty());
    assert_eq!(markers(&doc, "c & d").len(), 1);
    assert_eq!(markers(&doc, "e").len(), 2);
    assert_eq!(
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count(),
        4
    );
}

#[test]
fn data_land_on_the_pixels_of_their_axes() {
    // Data spanning exactly [0, 10] × [0, 1]: nice axes are the same ranges, so the
    // corners and the centre of the data are the plot area's.
    let pts = vec![(0.0, 0.0), (10.0, 1.0), (5.0, 0.5), (2.5, 0.25)];
    let neg = vec![(0.0, -0.387), (1.0, 0.0), (2.0, 0.256)];
    let fig = Figure::new(
        "px",
        vec![
            panel("a", vec![Series::new("s", pts, Style::LineMarkers)]),
            panel("b", vec![Series::new("n", neg, Style::Markers)]),
        ],
        2,
    );
    let frames = fig.layout().unwrap();
    let f = &frames[0];
    assert_eq!((f.x_range, f.y_range), ((0.0, 10.0), (0.0, 1.0)));
    let (l, t, w, h) = (f.left, f.top, f.width, f.height);
    assert!(l > 0.0 && t > 0.0 && l + w < PANEL_WIDTH && w > 300.0 && h > 200.0);
    let svg = fig.to_svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let got = markers(&doc, "s");
    let want = [
        (l, t + h),
        (l + w, t),
        (l + w / 2.0, t + h / 2.0),
        (l + w / 4.0, t + 0.75 * h),
    ];
    assert_eq!(got.len(), 4);
    for (g, e) in got.iter().zip(want) {
        assert!(near(*g, e), "{g:?} vs {e:?}");
    }
    let line = doc
        .descendants()
        .find(|n| n.has_tag_name("polyline"))
        .unwrap()
        .attribute("points")
        .unwrap();
    let first: Vec<f64> = line
        .split(' ')
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(near((first[0], first[1]), (l, t + h)), "{line}");

    // Second panel: one cell to the right; y from −0.387…0.256 widens to −0.4…0.3 (step
    // 0.1), so y = 0 sits 3/7 of the height below the top.
    let g = &frames[1];
    assert_eq!(g.left, PANEL_WIDTH + l);
    assert!((g.y_range.0 + 0.4).abs() < 1e-12 && (g.y_range.1 - 0.3).abs() < 1e-12);
    assert_eq!(g.y_ticks.len(), 8);
    let got = markers(&doc, "n");
    assert!(
        near(
            got[1],
            (g.left + g.width / 2.0, g.top + g.height * 3.0 / 7.0)
        ),
        "{got:?}"
    );
}

#[test]
fn bad_data_are_refused_with_an_error_naming_them() {
    let nan = figure(vec![Series::new(
        "tau_cover",
        vec![(0.0, 1.0), (5.0, f64::NAN)],
        Style::Line,
    )]);
    let e = nan.to_svg().unwrap_err();
    assert!(matches!(e, PlotError::NonFinite { index: 1, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("tau_cover") && msg.contains("point 1"),
        "{msg}"
    );
    let inf = figure(vec![Series::new(
        "s",
        vec![(f64::INFINITY, 0.0)],
        Style::Markers,
    )]);
    assert!(matches!(
        inf.layout(),
        Err(PlotError::NonFinite { index: 0, .. })
    ));

    let empty = figure(vec![Series::new("nothing", vec![], Style::Line)]);
    let e = empty.to_svg().unwrap_err();
    assert!(
        e.to_string().contains("\"nothing\"") && e.to_string().contains("empty"),
        "{e}"
    );
    assert!(matches!(
        figure(vec![]).layout(),
        Err(PlotError::NoSeries { .. })
    ));
    assert!(matches!(
        Figure::new("f", vec![], 1).layout(),
        Err(PlotError::NoPanels { .. })
    ));

    let ok = || vec![Series::new("s", vec![(0.0, 0.0), (1.0, 1.0)], Style::Line)];
    let mut p = panel("r", ok());
    p.x = Axis::new("x").fixed(1.0, 1.0, 0.1);
    let e = Figure::new("f", vec![p], 1).layout().unwrap_err();
    assert!(matches!(e, PlotError::BadRange { axis: "x", .. }), "{e:?}");
    let mut p = panel("r", ok());
    p.y = Axis::new("y").fixed(0.0, 1.0, 1e-9);
    let e = Figure::new("f", vec![p], 1).layout().unwrap_err();
    assert!(matches!(e, PlotError::BadStep { axis: "y", .. }), "{e:?}");
}

#[test]
fn write_is_atomic() {
    let dir = tempfile::tempdir().unwrap();
    let good = figure(vec![Series::new(
        "s",
        vec![(0.0, 1.0), (1.0, 2.0)],
        Style::Line,
    )]);
    let path = dir.path().join("fig.svg");
    good.write(&path).unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        good.to_svg().unwrap()
    );

    // Bad data: an error, and neither the file nor a temporary appears.
    let bad = figure(vec![Series::new("s", vec![(0.0, f64::NAN)], Style::Line)]);
    let bad_path = dir.path().join("bad.svg");
    assert!(bad.write(&bad_path).is_err());
    // A directory that does not exist: an I/O error naming the path.
    let missing = dir.path().join("no/such/dir/fig.svg");
    let e = good.write(&missing).unwrap_err();
    assert!(
        matches!(e, PlotError::Io { .. }) && e.to_string().contains("no/such/dir"),
        "{e}"
    );
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["fig.svg"]);
}
