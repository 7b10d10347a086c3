//! Bad and unsupported STEP: small hand-written files give the error
//! (file, line, entity, what) or the listed warning, never a panic; a
//! hand-written cube without PCURVEs converts by inverting its edges.

use patchtrace_converters::step::{read_step, StepPlace};

const HEAD: &str =
    "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('CONFIG_CONTROL_DESIGN'));\nENDSEC;\nDATA;\n";

/// A unit-less square face on the plane z = 0, edges as bare LINEs
/// (no PCURVE), in a representation with millimetres; `extra` entities
/// follow, `surface` replaces the plane.
fn square(surface: &str, extra: &str) -> String {
    format!(
        "{HEAD}\
#1 = ( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNIT_ASSIGNED_CONTEXT((#2,#3)) REPRESENTATION_CONTEXT('','') );
#2 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );
#3 = ( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) );
#10 = ADVANCED_BREP_SHAPE_REPRESENTATION('',(#11),#1);
#11 = SHELL_BASED_SURFACE_MODEL('',(#12));
#12 = OPEN_SHELL('',(#13));
#13 = ADVANCED_FACE('',(#14),#20,.T.);
#14 = FACE_OUTER_BOUND('',#15,.T.);
#15 = EDGE_LOOP('',(#41,#42,#43,#44));
#20 = {surface};
#21 = AXIS2_PLACEMENT_3D('',#22,#23,#24);
#22 = CARTESIAN_POINT('',(0.,0.,0.));
#23 = DIRECTION('',(0.,0.,1.));
#24 = DIRECTION('',(1.,0.,0.));
#31 = VERTEX_POINT('',#35);
#32 = VERTEX_POINT('',#36);
#33 = VERTEX_POINT('',#37);
#34 = VERTEX_POINT('',#38);
#35 = CARTESIAN_POINT('',(0.,0.,0.));
#36 = CARTESIAN_POINT('',(10.,0.,0.));
#37 = CARTESIAN_POINT('',(10.,10.,0.));
#38 = CARTESIAN_POINT('',(0.,10.,0.));
#41 = ORIENTED_EDGE('',*,*,#51,.T.);
#42 = ORIENTED_EDGE('',*,*,#52,.T.);
#43 = ORIENTED_EDGE('',*,*,#53,.T.);
#44 = ORIENTED_EDGE('',*,*,#54,.F.);
#51 = EDGE_CURVE('',#31,#32,#61,.T.);
#52 = EDGE_CURVE('',#32,#33,#62,.T.);
#53 = EDGE_CURVE('',#33,#34,#63,.T.);
#54 = EDGE_CURVE('',#31,#34,#64,.T.);
#61 = LINE('',#35,#71);
#62 = LINE('',#36,#72);
#63 = LINE('',#37,#73);
#64 = LINE('',#35,#72);
#71 = VECTOR('',#81,1.);
#72 = VECTOR('',#82,1.);
#73 = VECTOR('',#83,1.);
#81 = DIRECTION('',(1.,0.,0.));
#82 = DIRECTION('',(0.,1.,0.));
#83 = DIRECTION('',(-1.,0.,0.));
{extra}ENDSEC;\nEND-ISO-10303-21;\n"
    )
}

#[test]
fn a_square_without_pcurves_converts_exactly() {
    let import = read_step(square("PLANE('',#21)", "").as_bytes(), "square.step").unwrap();
    assert!(import.warnings.is_empty(), "{:?}", import.warnings);
    assert_eq!(import.faces, 1);
    let o = &import.scene.objects[0];
    // Millimetres: the node scales to metres, and turns z up to y up.
    assert_eq!(o.transform[0], 1e-3);
    assert_eq!((o.transform[6], o.transform[9]), (-1e-3, 1e-3));
    let patchtrace_model::SurfaceData::Nurbs(n) = &o.surfaces[0] else {
        panic!()
    };
    // The plane's parameters are x and y: the trim is the square itself.
    assert_eq!(n.trim.len(), 1);
    let corners: Vec<[f64; 2]> = n.trim[0]
        .iter()
        .map(|c| [c.points[0][0], c.points[0][1]])
        .collect();
    assert_eq!(
        corners,
        vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
    );
    // Normal +z (same_sense .T.): ∂u × ∂v along z.
    let p = |i: usize| glam::DVec3::new(n.points[i][0], n.points[i][1], n.points[i][2]);
    assert!((p(1) - p(0)).cross(p(2) - p(0)).z > 0.0);
}

#[test]
fn a_reversed_face_turns_its_normal() {
    let text = square("PLANE('',#21)", "").replace(
        "#13 = ADVANCED_FACE('',(#14),#20,.T.);",
        "#13 = ADVANCED_FACE('',(#14),#20,.F.);",
    );
    let import = read_step(text.as_bytes(), "square.step").unwrap();
    let patchtrace_model::SurfaceData::Nurbs(n) = &import.scene.objects[0].surfaces[0] else {
        panic!()
    };
    let p = |i: usize| glam::DVec3::new(n.points[i][0], n.points[i][1], n.points[i][2]);
    assert!((p(1) - p(0)).cross(p(2) - p(0)).z < 0.0);
}

#[test]
fn an_unsupported_surface_is_listed_with_its_number() {
    let text = square("OFFSET_SURFACE('',#90,1.,.F.)", "#90 = PLANE('',#21);\n");
    // The only face is left out: the file has nothing to convert, and the
    // error lists why.
    let e = read_step(text.as_bytes(), "offset.step").unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("offset.step: no face could be converted: #13: face left out: its surface #20: OFFSET_SURFACE surfaces are not supported"), "{s}");
    // With a second, supported face the file converts and warns.
    let two = square("PLANE('',#21)", "").replace(
        "#12 = OPEN_SHELL('',(#13));",
        "#12 = OPEN_SHELL('',(#13,#91));",
    ) + "";
    let two = two.replace("ENDSEC;\nEND", "#91 = ADVANCED_FACE('',(#14),#92,.T.);\n#92 = OFFSET_SURFACE('',#20,1.,.F.);\nENDSEC;\nEND");
    let import = read_step(two.as_bytes(), "two.step").unwrap();
    assert_eq!(import.faces, 1);
    assert_eq!(import.warnings.len(), 1);
    assert_eq!(import.warnings[0].entity, 91);
    assert!(
        import.warnings[0]
            .to_string()
            .contains("#91: face left out: its surface #92: OFFSET_SURFACE"),
        "{}",
        import.warnings[0]
    );
}

#[test]
fn bad_data_names_the_file_line_and_entity() {
    let cases = [
        // A reference to nothing.
        ("#20 = PLANE('',#99);", "#20: refers to #99, which is not defined"),
        // A mistyped parameter.
        ("#20 = CYLINDRICAL_SURFACE('',#21,'big');", "#20: parameter 3 of CYLINDRICAL_SURFACE: expected a finite number, found the string 'big'"),
        ("#20 = CYLINDRICAL_SURFACE('',#21,-1.);", "#20: radius -1 must be > 0"),
        // Knots that do not add up, with huge multiplicities (never allocated).
        (
            "#20 = B_SPLINE_SURFACE_WITH_KNOTS('',1,1,((#35,#36),(#38,#37)),.UNSPECIFIED.,.F.,.F.,.F.,(2,999999999999),(2,2),(0.,1.),(0.,1.),.UNSPECIFIED.);",
            "#20: knot multiplicity 999999999999 (knot 2) is outside 1..=2",
        ),
        ("#20 = PLANE('',#24);", "#24: is a DIRECTION, expected a AXIS2_PLACEMENT_3D (referred to by #20)"),
    ];
    for (surface, want) in cases {
        let text = square("X()", "").replace("#20 = X();", surface);
        let e = read_step(text.as_bytes(), "bad.step").unwrap_err();
        assert!(matches!(e.place, StepPlace::Entity { .. }), "{e}");
        let s = e.to_string();
        assert!(
            s.starts_with("bad.step:") && s.contains(want),
            "{s}\nwanted: {want}"
        );
    }
    // The line is the entity's.
    let text = square("PLANE('',#99)", "");
    let e = read_step(text.as_bytes(), "bad.step").unwrap_err();
    let line = text.lines().position(|l| l.starts_with("#20 =")).unwrap() + 1;
    assert!(
        e.to_string()
            .starts_with(&format!("bad.step:{line}: #20: ")),
        "{e}"
    );
}

#[test]
fn not_step_or_broken_syntax_is_an_error_not_a_panic() {
    for (text, want) in [
        ("hello;", "not a STEP file"),
        (
            "ISO-10303-21;\nDATA;\n#1 = A(1,,2);\nENDSEC;\n",
            "bad.step:3: cannot parse the entity instance",
        ),
        (
            "ISO-10303-21;\nDATA;\n#1 = A(99999999999999999999999);\nENDSEC;\n",
            "bad.step:3: a number of more than 18 digits",
        ),
        (
            "ISO-10303-21;\nDATA;\n#1 = CARTESIAN_POINT('',(0.,0.,0.));\nENDSEC;\n",
            "bad.step: no B-rep face found",
        ),
    ] {
        let e = read_step(text.as_bytes(), "bad.step")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}\nwanted: {want}");
    }
    // Arbitrary bytes and truncations of a real file never panic.
    let real = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/step/holed_part.step"
    ))
    .unwrap();
    for cut in (0..real.len()).step_by(real.len() / 40) {
        let _ = read_step(&real[..cut], "cut.step");
    }
    let mut junk = real.clone();
    for k in (0..junk.len()).step_by(97) {
        junk[k] = b"#(),;'$*.E0"[k % 11];
    }
    let _ = read_step(&junk, "junk.step");
}
