//! Gmsh `.msh` 4.1: round trip of our meshes, reading meshes made by Gmsh, errors.

use crate::mesh_common as common;
use fluxmap::math::Vec2;

use common::*;
use fluxmap::mesh::{
    Geometry, MeshOptions, MshError, mesh_geometry, read_msh, read_msh_str, write_msh,
};

// Both Gmsh files below mesh the same model: the header, $Entities, the nodes on points
// and curves, and the line elements are the same text in both.
macro_rules! square_disc_head {
    () => {
        r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
3
1 3 "outer"
2 5 "plate"
2 7 "disc"
$EndPhysicalNames
$Entities
5 5 2 0
1 0 0 0 0 
2 1 0 0 0 
3 0 1 0 0 
4 1 1 0 0 
5 0.7 0.5 0 0 
1 -9.999999994736442e-08 -1e-07 -1e-07 1.0000001 1e-07 1e-07 1 3 2 1 -2 
2 -1e-07 -9.999999994736442e-08 -1e-07 1e-07 1.0000001 1e-07 1 3 2 3 -1 
3 0.9999999000000001 -9.999999994736442e-08 -1e-07 1.0000001 1.0000001 1e-07 1 3 2 2 -4 
4 -9.999999994736442e-08 0.9999999000000001 -1e-07 1.0000001 1.0000001 1e-07 1 3 2 4 -3 
5 0.2999999 0.2999999 -1e-07 0.7000000999999999 0.7000000999999999 1e-07 1 4 2 5 -5 
2 0.2999999 0.2999999 -1e-07 0.7000000999999999 0.7000000999999999 1e-07 1 7 1 5 
3 -9.999999994736442e-08 -9.999999994736442e-08 -1e-07 1.0000001 1.0000001 1e-07 1 5 5 1 3 4 2 -5 
$EndEntities
$Nodes
"#
    };
}

/// The nodes on the points and curves (after the $Nodes header line).
macro_rules! square_disc_boundary_nodes {
    () => {
        r#"0 1 0 1
1
0 0 0
0 2 0 1
2
1 0 0
0 3 0 1
3
0 1 0
0 4 0 1
4
1 1 0
0 5 0 1
5
0.7 0.5 0
1 1 0 7
6
7
8
9
10
11
12
0.1249999999999998 0 0
0.2499999999999998 0 0
0.3749999999999994 0 0
0.4999999999999988 0 0
0.6249999999999988 0 0
0.7499999999999991 0 0
0.8749999999999994 0 0
1 2 0 7
13
14
15
16
17
18
19
0 0.8750000000000001 0
0 0.7500000000000002 0
0 0.6250000000000007 0
0 0.5000000000000011 0
0 0.3750000000000012 0
0 0.2500000000000009 0
0 0.1250000000000006 0
1 3 0 7
20
21
22
23
24
25
26
1 0.1249999999999998 0
1 0.2499999999999998 0
1 0.3749999999999994 0
1 0.4999999999999988 0
1 0.6249999999999988 0
1 0.7499999999999991 0
1 0.8749999999999994 0
1 4 0 7
27
28
29
30
31
32
33
0.8750000000000001 1 0
0.7500000000000002 1 0
0.6250000000000007 1 0
0.5000000000000011 1 0
0.3750000000000012 1 0
0.2500000000000009 1 0
0.1250000000000006 1 0
1 5 0 8
34
35
36
37
38
39
40
41
0.6532088886237957 0.6285575219373079 0
0.5347296355333863 0.6969615506024416 0
0.4000000000000004 0.6732050807568879 0
0.3120614758428184 0.5684040286651341 0
0.3120614758428181 0.4315959713348669 0
0.3999999999999991 0.3267949192431128 0
0.5347296355333852 0.3030384493975582 0
0.653208888623795 0.3714424780626914 0
"#
    };
}

/// The line elements (after the $Elements header line).
macro_rules! square_disc_boundary_lines {
    () => {
        r#"1 1 1 8
1 1 6 
2 6 7 
3 7 8 
4 8 9 
5 9 10 
6 10 11 
7 11 12 
8 12 2 
1 2 1 8
9 3 13 
10 13 14 
11 14 15 
12 15 16 
13 16 17 
14 17 18 
15 18 19 
16 19 1 
1 3 1 8
17 2 20 
18 20 21 
19 21 22 
20 22 23 
21 23 24 
22 24 25 
23 25 26 
24 26 4 
1 4 1 8
25 4 27 
26 27 28 
27 28 29 
28 29 30 
29 30 31 
30 31 32 
31 32 33 
32 33 3 
1 5 1 9
33 5 34 
34 34 35 
35 35 36 
36 36 37 
37 37 38 
38 38 39 
39 39 40 
40 40 41 
41 41 5 
"#
    };
}

/// Made by Gmsh 4.15.2 (Python API, OpenCASCADE): unit square fragmented with a disc of
/// radius 0.2 at (0.5, 0.5); physical surfaces 5 "plate" and 7 "disc", physical curves 3
/// "outer" (the square) and 4 (unnamed, the circle); MeshSizeMax 0.45.
const GMSH_SQUARE_DISC: &str = concat!(
    square_disc_head!(),
    "12 95 1 95\n",
    square_disc_boundary_nodes!(),
    r#"2 2 0 4
42
43
44
45
0.5652703644666137 0.476243530154446 0
0.4370047497309262 0.522928395998093 0
0.4826351822333065 0.4015192246987793 0
0.55 0.5866025403784438 0
2 3 0 50
46
47
48
49
50
51
52
53
54
55
56
57
58
59
60
61
62
63
64
65
66
67
68
69
70
71
72
73
74
75
76
77
78
79
80
81
82
83
84
85
86
87
88
89
90
91
92
93
94
95
0.1857667152637635 0.881655628235795 0
0.1051163933341567 0.1788718014954001 0
0.9018325315870996 0.8213917477592925 0
0.8124204126004859 0.09723729360062527 0
0.7019202389779651 0.8733503205345008 0
0.8818172786507397 0.3484149355893039 0
0.09770089501820295 0.6852912672331675 0
0.3107140615011187 0.1017311260932915 0
0.4375000000000012 0.8957936513183404 0
0.7872939121053143 0.6029448862049807 0
0.6535400670991846 0.2364798377820116 0
0.105752470280431 0.4404470316797885 0
0.2742204525517872 0.3113966093123114 0
0.8333002605656723 0.4774429181626685 0
0.556402571078109 0.177104491987531 0
0.7427980228831759 0.7304362167933749 0
0.2757560214240141 0.6982670945294256 0
0.6732622274729079 0.1117169904953952 0
0.8753545168949484 0.7013997650774859 0
0.5625000000000009 0.8917468245269455 0
0.312500000000001 0.8917468245269451 0
0.1035769726725184 0.5596760181390393 0
0.133588526926869 0.3061683393727094 0
0.7628576043910775 0.3030384493975571 0
0.6250000000000006 0.7834640195980438 0
0.09104240987800483 0.809251130146218 0
0.1874999999999997 0.1000801578602786 0
0.8176446543844149 0.9008682826049851 0
0.881527906846604 0.1975878841549165 0
0.4495726638881981 0.1140309880064999 0
0.2104160046812906 0.500007473871407 0
0.3626260035706699 0.7940134163405579 0
0.3576661295614375 0.2139488699086536 0
0.9017360944089813 0.5619080303528027 0
0.2281342606458949 0.2020328173404408 0
0.2617131362350258 0.80402255142209 0
0.4870592731840098 0.7891974238572028 0
0.7567216436820521 0.1892120910861012 0
0.2072077860566392 0.3979230851142166 0
0.1952380517592542 0.6276792793193167 0
0.7624725899435643 0.4024550206202898 0
0.9235811947718739 0.4374999999999991 0
0.9091300919306182 0.9091300919306181 0
0.9091300919306181 0.09086990806938178 0
0.09086990806938178 0.09086990806938189 0
0.09086990806938189 0.9091300919306182 0
0.5620698387359014 0.07600373898692969 0
0.8079099929455208 0.8054892665539279 0
0.1765157980642864 0.7531900091008832 0
0.4596742000122258 0.2269835437086711 0
$EndNodes
$Elements
7 197 1 197
"#,
    square_disc_boundary_lines!(),
    r#"2 2 2 15
42 38 44 43 
43 38 43 37 
44 42 44 41 
45 39 44 38 
46 34 45 5 
47 43 45 36 
48 36 45 35 
49 5 45 42 
50 41 44 40 
51 5 42 41 
52 37 43 36 
53 43 44 42 
54 40 44 39 
55 42 45 43 
56 35 45 34 
2 3 2 141
57 47 80 68 
58 68 80 58 
59 69 74 51 
60 69 83 74 
61 59 86 51 
62 51 87 59 
63 61 93 50 
64 50 70 61 
65 60 63 56 
66 51 86 69 
67 55 64 61 
68 60 92 63 
69 64 93 61 
70 61 70 34 
71 36 82 77 
72 35 82 36 
73 34 70 35 
74 58 84 68 
75 48 93 64 
76 55 61 34 
77 40 60 56 
78 5 59 55 
79 74 83 49 
80 5 55 34 
81 40 56 41 
82 38 58 39 
83 36 62 37 
84 85 94 52 
85 36 77 62 
86 58 78 39 
87 62 94 85 
88 33 46 32 
89 19 47 18 
90 26 48 25 
91 12 49 11 
92 32 66 31 
93 58 80 78 
94 18 68 17 
95 25 64 24 
96 11 63 10 
97 29 50 28 
98 46 66 32 
99 30 65 29 
100 22 51 21 
101 47 68 18 
102 8 53 7 
103 31 54 30 
104 48 64 25 
105 49 63 11 
106 15 52 14 
107 16 67 15 
108 17 57 16 
109 56 69 41 
110 31 66 54 
111 17 68 57 
112 29 65 50 
113 54 65 30 
114 15 67 52 
115 57 67 16 
116 77 81 62 
117 9 75 8 
118 79 87 23 
119 50 73 28 
120 51 74 21 
121 53 72 7 
122 52 71 14 
123 50 93 73 
124 72 80 47 
125 24 79 23 
126 65 70 50 
127 28 73 27 
128 21 74 20 
129 7 72 6 
130 14 71 13 
131 8 75 53 
132 71 94 46 
133 9 92 75 
134 4 88 26 
135 27 88 4 
136 2 89 12 
137 20 89 2 
138 1 90 19 
139 6 90 1 
140 3 91 33 
141 13 91 3 
142 63 92 10 
143 59 79 55 
144 57 76 67 
145 59 87 79 
146 22 87 51 
147 37 76 38 
148 55 79 64 
149 66 77 54 
150 46 94 81 
151 78 80 53 
152 64 79 24 
153 68 84 57 
154 67 85 52 
155 75 92 60 
156 65 82 70 
157 75 78 53 
158 66 81 77 
159 60 95 75 
160 38 84 58 
161 62 85 37 
162 75 95 78 
163 63 83 56 
164 53 80 72 
165 77 82 54 
166 70 82 35 
167 49 83 63 
168 46 81 66 
169 54 82 65 
170 5 86 59 
171 41 86 5 
172 56 83 69 
173 39 95 40 
174 19 90 47 
175 33 91 46 
176 26 88 48 
177 12 89 49 
178 23 87 22 
179 40 95 60 
180 10 92 9 
181 69 86 41 
182 57 84 76 
183 76 85 67 
184 76 84 38 
185 37 85 76 
186 52 94 71 
187 73 88 27 
188 74 89 20 
189 72 90 6 
190 71 91 13 
191 48 88 73 
192 47 90 72 
193 49 89 74 
194 46 91 71 
195 73 93 48 
196 78 95 39 
197 81 94 62 
$EndElements
"#
);

/// The same model after `gmsh.model.mesh.recombine()` (quadrangles).
const GMSH_QUADS: &str = concat!(
    square_disc_head!(),
    "12 94 1 94\n",
    square_disc_boundary_nodes!(),
    r#"2 2 0 4
42
43
44
45
0.5827990261408329 0.4700092482662819 0
0.4441301164699733 0.5204709680891235 0
0.4937702493028919 0.4190816174034553 0
0.5474338330335614 0.5662776114341872 0
2 3 0 49
46
47
48
49
50
51
52
53
54
55
56
57
58
59
60
61
62
63
64
65
66
67
68
69
70
71
72
73
74
75
76
77
78
79
80
81
82
83
84
85
86
87
88
89
90
91
92
93
94
0.1900467448517483 0.879462615979791 0
0.108457319967004 0.1861073941398207 0
0.8090633906094069 0.1020665042554313 0
0.7013534206696423 0.8566340454407138 0
0.8818172211280755 0.3484149466124548 0
0.1120652656701491 0.6868277610899622 0
0.3429762918450522 0.1313874089195874 0
0.4452393083762528 0.9170896529636783 0
0.7849778020967146 0.5996625231015756 0
0.6262835765477407 0.2184233137935795 0
0.1014046720705765 0.4065735376524267 0
0.2787559981448332 0.305268801694336 0
0.8534458089247339 0.5140395198686575 0
0.5643952647307203 0.1761692293351474 0
0.7115376763889596 0.6915490270776128 0
0.2611521063578811 0.7057800728224962 0
0.6838158313394032 0.1290006325073325 0
0.8687333856018939 0.6764441932371468 0
0.5807836740384194 0.8775372001792523 0
0.3379582751857093 0.8826782931229902 0
0.1177153592817071 0.5245798429913119 0
0.1282701992424998 0.3102951860241268 0
0.7306155505487071 0.2764101655591383 0
0.6345213477509349 0.7698026171573373 0
0.1178526145200511 0.8120913029215387 0
0.2200098246597143 0.09912093113135029 0
0.8623993892398807 0.8574402241649393 0
0.8867912378937381 0.2204962613479478 0
0.4798398978350722 0.1079720720199857 0
0.2094750443796905 0.4949332015354146 0
0.3815158908862015 0.7873113378720813 0
0.3781865975728976 0.2491719087824774 0
0.92153743548773 0.5848958918800783 0
0.2036481690713887 0.2187895551486255 0
0.2652648237167591 0.8077917299182945 0
0.4777142806101391 0.8075661390497959 0
0.7804816076070996 0.1775430109593097 0
0.2071522917377735 0.4007028949342152 0
0.1988310926577358 0.6265642788403086 0
0.7817608272157985 0.4359633914498331 0
0.9081675681343563 0.4574921625798914 0
0.910438127562782 0.9099921773162993 0
0.8893797742330647 0.1100325830536404 0
0.1131537770124817 0.1071494681211069 0
0.1011763735512785 0.8985540568585388 0
0.5882104548946061 0.1037026032806769 0
0.7886334156124022 0.7746086030089316 0
0.1725984826688541 0.7528665336564511 0
0.4885158048539304 0.2042542805385278 0
$EndNodes
$Elements
9 126 1 126
"#,
    square_disc_boundary_lines!(),
    r#"2 2 2 3
42 5 42 41 
43 40 44 39 
44 35 45 34 
2 2 3 6
45 44 40 41 42 
46 45 42 5 34 
47 38 39 44 43 
48 45 35 36 43 
49 42 45 43 44 
50 43 36 37 38 
2 3 2 13
51 31 53 30 
52 15 51 14 
53 16 66 15 
54 24 78 23 
55 64 69 49 
56 67 83 56 
57 65 80 76 
58 38 83 57 
59 52 79 71 
60 53 81 64 
61 41 85 5 
62 46 90 70 
63 80 93 61 
2 3 3 63
64 49 69 60 92 
65 50 86 58 85 
66 84 61 93 51 
67 69 35 34 60 
68 51 93 70 14 
69 73 88 20 21 
70 68 82 73 50 
71 50 73 21 22 
72 93 80 46 70 
73 48 82 62 11 
74 81 35 69 64 
75 78 58 86 23 
76 66 84 51 15 
77 79 52 77 57 
78 59 91 62 55 
79 33 90 46 32 
80 76 80 61 36 
81 75 37 84 66 
82 76 81 53 65 
83 57 83 67 79 
84 36 35 81 76 
85 5 85 58 54 
86 63 92 60 54 
87 74 94 77 52 
88 29 64 49 28 
89 56 83 75 66 
90 34 5 54 60 
91 59 94 74 91 
92 55 68 41 40 
93 65 53 31 32 
94 30 53 64 29 
95 40 94 59 55 
96 46 80 65 32 
97 56 66 16 17 
98 67 56 17 18 
99 71 89 6 7 
100 52 71 7 8 
101 74 52 8 9 
102 47 89 71 79 
103 57 77 39 38 
104 12 88 48 11 
105 63 78 24 25 
106 70 90 13 14 
107 19 89 47 18 
108 72 87 27 28 
109 48 88 73 82 
110 75 83 38 37 
111 26 87 72 25 
112 61 84 37 36 
113 62 91 10 11 
114 78 63 54 58 
115 2 20 88 12 
116 1 6 89 19 
117 3 13 90 33 
118 4 27 87 26 
119 63 25 72 92 
120 67 18 47 79 
121 82 68 55 62 
122 85 41 68 50 
123 49 92 72 28 
124 39 77 94 40 
125 9 10 91 74 
126 22 23 86 50 
$EndElements
"#
);

fn model() -> Geometry {
    let mut g = Geometry::new();
    let o = g.add_boundary("outer \"box\"");
    let c = g.add_boundary("interface");
    let _unused = g.add_boundary("unused tag");
    g.add_polygon(
        &[
            Vec2::zeros(),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
        o,
    );
    g.add_circle(Vec2::new(0.6, 0.5), 0.3, c);
    g.add_label("steel", Vec2::new(0.05, 0.05), 0.05);
    g.add_label("copper coil", Vec2::new(0.6, 0.5), 0.03);
    g
}

#[test]
fn round_trip_is_exact() {
    let mut m = mesh_geometry(&model(), &MeshOptions::default()).unwrap();
    // Names with quotes are written with ' (Gmsh names cannot contain ").
    m.boundary_names[0] = "outer 'box'".into();
    m.region_names[0] = "steel grade\n2".into();
    let mut buf = Vec::new();
    write_msh(&m, &mut buf).unwrap();
    let text = String::from_utf8(buf.clone()).unwrap();
    assert!(text.starts_with("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"));
    assert!(text.contains("2 2 \"copper coil\""));
    assert!(text.contains("1 3 \"unused tag\""));
    let back = read_msh(&buf[..]).unwrap();
    assert_eq!(back.region_names[0], "steel grade 2");
    m.region_names[0] = "steel grade 2".into();
    assert_eq!(back, m);
    check_topology(&back);
}

#[test]
fn written_file_structure() {
    let m = mesh_geometry(&model(), &MeshOptions::default()).unwrap();
    let mut buf = Vec::new();
    write_msh(&m, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = |s: &str| lines.iter().position(|l| *l == s).unwrap();
    // $Entities: 0 points, 3 curves (boundary tags), 2 surfaces (regions).
    assert_eq!(lines[at("$Entities") + 1], "0 3 2 0");
    // $Nodes header: blocks, count, min tag, max tag.
    let h: Vec<usize> = lines[at("$Nodes") + 1]
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(&h[1..], &[m.nodes.len(), 1, m.nodes.len()]);
    let h: Vec<usize> = lines[at("$Elements") + 1]
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    let ne = m.triangles.len() + m.boundary_edges.len();
    assert_eq!(&h[1..], &[ne, 1, ne]);
    // Two line blocks (the unused tag has no elements) and two triangle blocks.
    assert_eq!(h[0], 4);
}

#[test]
fn reads_a_mesh_made_by_gmsh() {
    let m = read_msh_str(GMSH_SQUARE_DISC).unwrap();
    check_topology(&m);
    assert_eq!(
        m.region_names,
        vec!["plate".to_string(), "disc".to_string()]
    );
    assert_eq!(
        m.boundary_names,
        vec!["outer".to_string(), "boundary4".to_string()]
    );
    // Total area of the unit square (Gmsh puts nodes exactly on the straight sides).
    let areas = region_areas(&m);
    assert!((areas[0] + areas[1] - 1.0).abs() < 1e-12);
    // Region assignment: the disc's triangles lie inside r = 0.2.
    for t in 0..m.triangles.len() {
        let c = centroid(&m, t);
        let inside = ((c.x - 0.5).powi(2) + (c.y - 0.5).powi(2)).sqrt() < 0.2;
        assert_eq!(region_of(&m, t) == "disc", inside);
    }
    // The circle's edges are tagged 1 ("boundary4"), the square's 0.
    for e in &m.boundary_edges {
        let p = m.nodes[e.nodes[0]];
        let r = ((p.x - 0.5).powi(2) + (p.y - 0.5).powi(2)).sqrt();
        if e.tag == 1 {
            assert!((r - 0.2).abs() < 1e-9);
        } else {
            assert!(p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0);
        }
    }
    // The square's boundary is closed: loop area 1.
    assert!((loop_area(&m, 0) - 1.0).abs() < 1e-12);
    // Writing it again and reading back gives the same mesh.
    let mut buf = Vec::new();
    write_msh(&m, &mut buf).unwrap();
    assert_eq!(read_msh(&buf[..]).unwrap(), m);
}

#[test]
fn clockwise_triangles_are_reoriented() {
    let text = GMSH_SQUARE_DISC.to_string();
    let m0 = read_msh_str(&text).unwrap();
    // Reverse the node order of every triangle line (4 numbers after the triangle block
    // headers) and read again: the same mesh comes back.
    let mut out = String::new();
    let mut in_tri = 0usize;
    let mut in_elems = false;
    for l in text.lines() {
        if l == "$Elements" {
            in_elems = true;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        if in_elems && in_tri == 0 && f.len() == 4 && f[0] == "2" && f[2] == "2" {
            in_tri = f[3].parse().unwrap();
            out.push_str(l);
        } else if in_tri > 0 {
            out.push_str(&format!("{} {} {} {}", f[0], f[1], f[3], f[2]));
            in_tri -= 1;
        } else {
            out.push_str(l);
        }
        out.push('\n');
    }
    assert_ne!(out, text);
    assert_eq!(read_msh_str(&out).unwrap(), m0);
}

#[test]
fn quadrangles_are_rejected() {
    match read_msh_str(GMSH_QUADS) {
        Err(MshError::UnsupportedElement {
            element_type: 3,
            name,
            dim: 2,
            ..
        }) => assert!(name.contains("quadrangle")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn surfaces_without_physical_groups_are_rejected() {
    // Drop the physical tag of surface 2 in $Entities.
    let text = GMSH_SQUARE_DISC.replace("1 7 1 5 \n", "0 1 5 \n");
    assert_ne!(text, GMSH_SQUARE_DISC);
    match read_msh_str(&text) {
        Err(MshError::NoPhysicalSurface { entity: 2 }) => {}
        other => panic!("{other:?}"),
    }
    let e = read_msh_str(&text).unwrap_err().to_string();
    assert!(
        e.contains("surface 2") && e.contains("physical group"),
        "{e}"
    );
}

#[test]
fn other_versions_and_malformed_files() {
    let v2 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
    assert!(matches!(
        read_msh_str(v2),
        Err(MshError::UnsupportedVersion { version }) if version == "2.2"
    ));
    let bin = "$MeshFormat\n4.1 1 8\n$EndMeshFormat\n";
    assert!(matches!(read_msh_str(bin), Err(MshError::Binary)));
    assert!(matches!(
        read_msh_str("hello\n"),
        Err(MshError::Format { line: 1, .. })
    ));
    // Truncated nodes section: error with a line number.
    let cut: String = GMSH_SQUARE_DISC
        .lines()
        .take(60)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(matches!(read_msh_str(&cut), Err(MshError::Format { .. })));
    // A (tagged) line element referring to a missing node.
    let text = GMSH_SQUARE_DISC.replacen("\n1 1 6 \n", "\n1 1 999 \n", 1);
    assert!(matches!(
        read_msh_str(&text),
        Err(MshError::MissingNode { node: 999, .. })
    ));
    // Only points and lines: no triangles.
    let header_only = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
    assert!(matches!(
        read_msh_str(header_only),
        Err(MshError::NoTriangles)
    ));
}

#[test]
fn hostile_counts_are_format_errors_not_aborts() {
    // A node count of 10^18 in the $Nodes header was handed to an allocation, which
    // aborted the process before any node was read; the file itself is fine otherwise.
    let text = GMSH_SQUARE_DISC.replacen("\n12 95 1 95\n", "\n12 1000000000000000000 1 95\n", 1);
    assert_ne!(text, GMSH_SQUARE_DISC);
    let m = read_msh_str(&text).expect("the count is only a hint");
    assert_eq!(m, read_msh_str(GMSH_SQUARE_DISC).unwrap());
    // A physical-tag count of 1e300 on an entity line overflowed the index arithmetic.
    let text = GMSH_SQUARE_DISC.replacen("\n1 0 0 0 0 \n", "\n1 0 0 0 1e300 \n", 1);
    assert_ne!(text, GMSH_SQUARE_DISC);
    match read_msh_str(&text) {
        Err(MshError::Format { line, message }) => {
            assert_eq!(line, 12, "{message}");
            assert!(message.contains("entity physical tags"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}
