//! Emission of the LMI program: SDPA read back and compared with the program
//! (and solved again), JSON structure, insta snapshots of the text outputs,
//! and property tests of the LMI construction against the theorem's formulas.

#[path = "lmi_common.rs"]
mod common;

use nalgebra::{DMatrix, SymmetricEigen};
use proptest::prelude::*;
use syncc::lmi::solve::{solve_standard, RawStatus};
use syncc::lmi::*;

fn programs() -> Vec<StageProgram> {
    let arm = common::paper_arm("arm1", [10.0, 12.0]);
    let h = DMatrix::from_row_slice(2, 2, &[2.0, 0.1, 0.1, 1.5]);
    let g2 = arm.gamma * arm.gamma;
    vec![
        build_stage1(&arm, Gamma2::Fixed(g2), true).expect("build"),
        build_stage1(&arm, Gamma2::Unknown, false).expect("build"),
        build_stage1(&arm, Gamma2::Fixed(g2), false).expect("build"),
        build_stage2(&arm, &h, GainBound::Absent, true).expect("build"),
        build_stage2(&arm, &h, GainBound::Unknown, false).expect("build"),
        build_stage2(&arm, &h, GainBound::Fixed(1.5), true).expect("build"),
    ]
}

#[test]
fn sdpa_reads_back_to_the_program() {
    for stage in programs() {
        let text = stage_sdpa(&stage);
        let parsed = parse_sdpa(&text).expect("parse");
        let form = standard_form(&stage);
        assert_eq!(parsed, form, "stage {} goal {:?}", stage.stage, stage.goal);
        // Block count: one per LMI plus a bounds block when the goal is capped.
        let capped = !stage.upper_bounds().is_empty();
        assert_eq!(parsed.blocks.len(), stage.lmis.len() + usize::from(capped));
    }
}

#[test]
fn sdpa_blocks_are_the_lmis_with_margin_and_sign() {
    // X(x) = sum_i F_i x_i - F_0 must equal -(G(x) + eps I) for `<=` and
    // G(x) - eps I for `>=`, at any point x.
    for stage in programs() {
        let parsed = parse_sdpa(&stage_sdpa(&stage)).expect("parse");
        let x: Vec<f64> = (0..stage.unknowns.len())
            .map(|k| 0.3 + 0.7 * k as f64)
            .collect();
        for (lmi, blk) in stage.lmis.iter().zip(&parsed.blocks) {
            let mut xm = -&blk.f0;
            for (k, fk) in blk.fi.iter().enumerate() {
                xm += fk * x[k];
            }
            let g = lmi.evaluate(&x, &[]);
            let eye = DMatrix::<f64>::identity(lmi.size(), lmi.size()) * lmi.margin;
            let expect = match lmi.sense {
                Sense::Le => -(g + eye),
                Sense::Ge => g - eye,
            };
            assert!((xm - expect).amax() < 1e-12);
        }
    }
}

#[test]
fn sdpa_text_solves_to_the_same_optimum() {
    let arm = common::paper_arm("arm2", [7.0, 9.0]);
    let stage = build_stage1(&arm, Gamma2::Fixed(arm.gamma * arm.gamma), true).expect("build");
    let direct = solve_standard(&standard_form(&stage), false).expect("solve");
    let reread =
        solve_standard(&parse_sdpa(&stage_sdpa(&stage)).expect("parse"), false).expect("solve");
    // Bit-identical data give bit-identical runs (Solved or AlmostSolved,
    // depending on the BLAS/LAPACK provider: this optimum is flat in H[1,2]).
    assert!(matches!(
        direct.status,
        RawStatus::Solved | RawStatus::AlmostSolved
    ));
    assert_eq!(direct.status, reread.status);
    assert_eq!(direct.iterations, reread.iterations);
    // Whatever the status, the point passes syncc's own certificate.
    let checks = certify_stage(&stage, &direct.x).expect("certify");
    assert!(checks.iter().all(|c| c.holds));
    assert_eq!(direct.x, reread.x);
}

#[test]
fn sdpa_parse_errors_name_the_line() {
    let e = parse_sdpa("\"title\n2\n1\n2\n0 -1\n0 1 1 x 1.0\n").expect_err("bad entry");
    assert!(matches!(e, LmiError::SdpaParse { line: 6, .. }), "{e:?}");
    let e = parse_sdpa("2\n1\n2\n0\n").expect_err("short c");
    assert!(matches!(e, LmiError::SdpaParse { line: 4, .. }), "{e:?}");
    let e = parse_sdpa("1\n1\n2\n1\n0 3 1 1 1.0\n").expect_err("block number");
    assert!(matches!(e, LmiError::SdpaParse { line: 5, .. }), "{e:?}");
    assert!(parse_sdpa("").is_err());
    let e = parse_sdpa("100000000\n1\n100000\n").expect_err("huge");
    assert!(matches!(e, LmiError::SdpaParse { line: 3, .. }), "{e:?}");
    // A declared block of 100000 x 100000 would take 160 GB as two dense
    // matrices: refused on its line before anything is allocated.
    let e = parse_sdpa("1\n1\n100000\n0\n").expect_err("huge block");
    assert!(
        matches!(e, LmiError::SdpaParse { line: 3, ref expected, .. } if expected.contains("entries")),
        "{e:?}"
    );
}

/// `pretty_json` of a JSON tree: sorted keys, two-space indent, a final newline.
fn tree_text(value: &serde_json::Value) -> String {
    serde_json::to_string_pretty(value).expect("a JSON value prints") + "\n"
}

#[test]
fn json_text_written_from_the_programs_is_the_sorted_tree_text() {
    // every goal kind, fixed matrices, vertices and atoms, a missing stage 2
    let stages = programs();
    let lmi_programs: Vec<LmiProgram> = stages
        .iter()
        .enumerate()
        .map(|(k, s)| LmiProgram {
            robot: format!("arm[{k}]"),
            stage1: s.clone(),
            stage2: (k % 2 == 0).then(|| stages[stages.len() - 1 - k].clone()),
        })
        .collect();
    for n in 0..=lmi_programs.len() {
        let programs = &lmi_programs[..n];
        assert_eq!(
            programs_json_text(programs),
            tree_text(&programs_json(programs)),
            "{n} programs"
        );
    }
    let robots: Vec<String> = vec!["arm[0]".into(), "arm[3]".into()];
    let problems = [
        ProblemPrograms {
            number: 1,
            robots: &robots,
            program: Some(&lmi_programs[0]),
        },
        ProblemPrograms {
            number: 2,
            robots: &robots[1..],
            program: None,
        },
    ];
    assert_eq!(
        problems_json_text(&problems, "ring.sync"),
        tree_text(&problems_json(&problems, "ring.sync"))
    );
}

#[test]
fn program_json_structure() {
    let arm = common::paper_arm("arm1", [10.0, 12.0]);
    let p = solve_robot(&arm, SolveOptions::default())
        .expect("program")
        .program;
    let v = program_json(&p);
    assert_eq!(v["format"], "syncc-lmi");
    assert_eq!(v["version"], 1);
    let stages = v["stages"].as_array().expect("stages");
    assert_eq!(stages.len(), 2);
    let s1 = &stages[0];
    assert_eq!(s1["stage"], 1);
    assert_eq!(s1["goal"]["kind"], "max_slack");
    assert_eq!(
        s1["unknowns"],
        serde_json::json!(["H[1,1]", "H[1,2]", "H[2,2]", "t"])
    );
    let lmis = s1["lmis"].as_array().expect("lmis");
    assert_eq!(lmis.len(), 33);
    assert_eq!(lmis[0]["eq"], "18");
    assert_eq!(lmis[0]["size"], 6);
    assert_eq!(lmis[0]["blocks"], 3);
    assert_eq!(lmis[0]["sense"], "<=");
    assert_eq!(lmis[0]["F0"].as_array().expect("F0").len(), 6);
    assert_eq!(lmis[0]["F"].as_array().expect("F").len(), 4);
    // F0 of (18): H1' in block (1,3), -gamma^2 I in block (2,2), -I in (3,3).
    assert_eq!(lmis[0]["F0"][0][4], 3.0);
    assert_eq!(lmis[0]["F0"][2][2], -0.5625);
    assert_eq!(lmis[0]["F0"][5][5], -1.0);
    assert_eq!(lmis[5]["eq"], "20");
    assert_eq!(lmis[5]["vertex"], 4);
    assert_eq!(lmis[5]["sense"], ">=");
    assert_eq!(lmis[5]["atom_values"][4]["name"], "cos_q2");
    let s2 = &stages[1];
    assert_eq!(s2["unknowns"].as_array().expect("unknowns").len(), 5);
    assert_eq!(s2["fixed"][0]["name"], "H");
    assert_eq!(s2["lmis"][0]["eq"], "19");
    // The solve's program holds the small form of (19): 2n square for
    // degree 2 (the full form, 6 square, is what `with_full_19` exports).
    assert_eq!(s2["lmis"][0]["size"], 4);
    assert_eq!(s2["lmis"][0]["small_form_of"], 2);
    assert_eq!(s2["lmis"][0]["blocks"], 2);
}

#[test]
fn snapshot_lmi_text_example() {
    let arm = common::paper_arm("arm1", [10.0, 12.0]);
    let p = solve_robot(&arm, SolveOptions::default())
        .expect("program")
        .program;
    insta::assert_snapshot!("lmi_text_arm1", program_text(&p));
}

#[test]
fn snapshot_lmi_text_small_min_gamma_and_max_gain() {
    // A one-vertex program keeps this snapshot short and shows the other goals.
    let mut arm = common::paper_arm("arm1", [10.0, 12.0]);
    arm.vertices.truncate(1);
    arm.objective = Objective::MinGamma;
    let p1 = solve_robot(&arm, SolveOptions::default())
        .expect("program")
        .program;
    arm.objective = Objective::MaxSyncGain;
    let p2 = solve_robot(&arm, SolveOptions::default())
        .expect("program")
        .program;
    let text = format!(
        "{}{}",
        stage_text(&p1.stage1),
        stage_text(p2.stage2.as_ref().expect("stage 2"))
    );
    insta::assert_snapshot!("lmi_text_goals", text);
    insta::assert_snapshot!("sdpa_goals_stage1", stage_sdpa(&p1.stage1));
}

fn solve_text(inputs: &[RobotLmiInput]) -> String {
    solve_all(inputs, SolveOptions::default())
        .into_iter()
        .map(|r| {
            r.map(|s| s.solution.to_text())
                .unwrap_or_else(|e| format!("error: {e}\n"))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn snapshot_solve_text_example() {
    insta::assert_snapshot!("solve_text_example", solve_text(&common::paper_arms()));
}

#[test]
fn snapshot_solve_text_paper_gains() {
    let (h, ks) = common::paper_gains();
    let arms: Vec<RobotLmiInput> = common::paper_arms()
        .into_iter()
        .map(|mut a| {
            a.fixed_h = Some(h.clone());
            a.fixed_ks = Some(ks.clone());
            a
        })
        .collect();
    insta::assert_snapshot!("solve_text_paper_gains", solve_text(&arms));
}

#[test]
fn snapshot_solve_text_infeasible() {
    let mut arm = common::paper_arm("arm1", [10.0, 12.0]);
    arm.gamma = 0.01;
    insta::assert_snapshot!("solve_text_infeasible", solve_text(&[arm]));
}

fn mat2(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, v)
}

fn eigs(m: &DMatrix<f64>) -> Vec<f64> {
    let mut e: Vec<f64> = SymmetricEigen::new(m.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(|a, b| a.total_cmp(b));
    e
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The program's (18), (19), (20) at (H, Ks, gamma) equal the matrices
    /// written from the theorem, for random weights, gains and degree.
    #[test]
    fn lmis_match_theorem(
        kv in proptest::collection::vec(-5.0f64..5.0, 4),
        h1v in proptest::collection::vec(-3.0f64..3.0, 4),
        h2v in proptest::collection::vec(-3.0f64..3.0, 4),
        jv in proptest::collection::vec(-3.0f64..3.0, 4),
        hv in proptest::collection::vec(-3.0f64..3.0, 3),
        ksv in proptest::collection::vec(-3.0f64..3.0, 4),
        gamma in 0.1f64..2.0,
        degree in 1usize..4,
    ) {
        let mut arm = common::paper_arm("p", [7.0, 9.0]);
        arm.k = mat2(&kv);
        arm.h1 = mat2(&h1v);
        arm.h2 = mat2(&h2v);
        arm.j = mat2(&jv);
        arm.degree = degree;
        arm.vertices.truncate(3);
        let h = mat2(&[hv[0], hv[1], hv[1], hv[2]]);
        let ks = mat2(&ksv);
        let n = 2;
        let s1 = build_stage1(&arm, Gamma2::Fixed(gamma * gamma), true).expect("build");
        let mut x1: Vec<f64> = vec![h[(0, 0)], h[(0, 1)], h[(1, 1)], 0.25];
        // (18) with slack t = 0.25 adds 0.25 I.
        let i = DMatrix::<f64>::identity(n, n);
        let hk = &h * &arm.k;
        let mut m18 = DMatrix::zeros(6, 6);
        m18.view_mut((0, 0), (2, 2)).copy_from(&(-(&hk + hk.transpose())));
        m18.view_mut((0, 2), (2, 2)).copy_from(&h);
        m18.view_mut((2, 0), (2, 2)).copy_from(&h);
        m18.view_mut((0, 4), (2, 2)).copy_from(&arm.h1.transpose());
        m18.view_mut((4, 0), (2, 2)).copy_from(&arm.h1);
        m18.view_mut((2, 2), (2, 2)).copy_from(&(-&i * (gamma * gamma)));
        m18.view_mut((4, 4), (2, 2)).copy_from(&(-&i));
        let with_t = &m18 + DMatrix::<f64>::identity(6, 6) * 0.25;
        prop_assert!((s1.lmis[0].evaluate(&x1, &[]) - &with_t).amax() < 1e-12);
        prop_assert!((s1.lmis[0].evaluate(&x1, &[3]) - &m18).amax() < 1e-12);
        for (l, v) in s1.lmis[1..].iter().zip(&arm.vertices) {
            let hd = &h * &v.d;
            let expect = &hd + hd.transpose() - &i * 0.25;
            prop_assert!((l.evaluate(&x1, &[]) - expect).amax() < 1e-12);
        }
        x1[3] = 0.0;
        // The certificate's extreme eigenvalues are those of these matrices.
        let checks = certify_stage(&s1, &x1).expect("certify");
        let e18 = *eigs(&m18).last().expect("eig");
        prop_assert!((checks[0].extreme_eigenvalue - e18).abs() < 1e-9 * (1.0 + e18.abs()));

        let s2 = build_stage2(&arm, &h, GainBound::Absent, false).expect("build");
        let x2: Vec<f64> = vec![ks[(0, 0)], ks[(0, 1)], ks[(1, 0)], ks[(1, 1)]];
        let a = arm.h1.transpose() * &arm.h2;
        let b = arm.h1.transpose() * &arm.j * &ks;
        let c = &h * &ks;
        let s = &a + a.transpose() - &b - b.transpose() - &c - c.transpose();
        let t = &arm.h2 - &arm.j * &ks;
        let size = (degree + 1) * n;
        let mut m19 = DMatrix::zeros(size, size);
        for d in 0..degree {
            m19.view_mut((d * n, d * n), (n, n)).copy_from(&s);
            m19.view_mut((d * n, degree * n), (n, n)).copy_from(&t.transpose());
            m19.view_mut((degree * n, d * n), (n, n)).copy_from(&t);
        }
        m19.view_mut((degree * n, degree * n), (n, n)).copy_from(&(-&i));
        prop_assert!((s2.lmis[0].evaluate(&x2, &[]) - &m19).amax() < 1e-12);
        prop_assert_eq!(s2.lmis[0].blocks, degree + 1);
    }

    /// The reader returns errors, never panics, on arbitrary text.
    #[test]
    fn sdpa_reader_never_panics(text in "[0-9 .e\\-\n\"*]{0,200}") {
        let _ = parse_sdpa(&text);
    }

    /// SDPA text reads back exactly, for random data.
    #[test]
    fn sdpa_roundtrip_random(
        kv in proptest::collection::vec(-5.0f64..5.0, 4),
        hv in proptest::collection::vec(-3.0f64..3.0, 3),
        margin in 0.0f64..1.0,
    ) {
        let mut arm = common::paper_arm("p", [7.0, 9.0]);
        arm.k = mat2(&kv);
        arm.margin = margin;
        arm.vertices.truncate(2);
        let h = mat2(&[hv[0], hv[1], hv[1], hv[2]]);
        for stage in [
            build_stage1(&arm, Gamma2::Unknown, false).expect("build"),
            build_stage2(&arm, &h, GainBound::Unknown, false).expect("build"),
        ] {
            let parsed = parse_sdpa(&stage_sdpa(&stage)).expect("parse");
            prop_assert_eq!(parsed, standard_form(&stage));
        }
    }
}

#[test]
fn an_lmi_at_its_margin_is_not_proved() {
    // H = I/2 makes (20) at a vertex the vertex matrix itself: D = diag(eps, 1)
    // has lambda_min exactly eps, which meets the margin by the computed
    // eigenvalue but cannot be proved to exceed it; diag(2 eps, 1) can
    let i = DMatrix::<f64>::identity(2, 2);
    let vertex = |index: usize, low: f64| syncc::lmi::VertexInput {
        index,
        atom_values: vec![("m".into(), low)],
        d: DMatrix::from_row_slice(2, 2, &[low, 0.0, 0.0, 1.0]),
    };
    let mut arm = RobotLmiInput::new(
        "edge",
        0.75,
        &i * 6.0,
        &i * 3.0,
        &i * 3.0,
        &i * 3.0,
        1,
        vec![vertex(0, 1e-6), vertex(1, 2e-6)],
    );
    arm.fixed_h = Some(&i * 0.5);
    arm.fixed_ks = Some(i.clone());
    let text = solve_text(&[arm]);
    assert!(text.contains("(20) vertex 0"), "{text}");
    insta::assert_snapshot!("lmi_at_its_margin_is_not_proved", text);
}
