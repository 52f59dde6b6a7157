use syncc::polytope::*;
use syncc::symbolic::*;
use syncc::symbolic::models::*;

#[test]
fn explore() {
    let mut pool = ExprPool::new();
    let m = planar2(&mut pool).unwrap();
    for e in m.a.entries() { println!("A: {}", pool.display(*e)); }
    let sb = SampleBox::with_params(vec![Interval::new(10.0,12.0),Interval::new(10.0,12.0),Interval::new(0.4,0.5),Interval::new(0.4,0.5),Interval::point(0.3),Interval::point(0.3),Interval::point(9.8)], 2);
    println!("{:?}", check_symmetric(&mut pool, &m.a, &sb, &CheckOptions::default()));
    println!("{:?}", check_skew_symmetry(&mut pool, &m.a, &m.b, &sb, &CheckOptions::default()));
    let bauto = christoffel_coriolis(&mut pool, &m.a, 2).unwrap();
    for e in bauto.entries() { println!("Bauto: {}", pool.display(*e)); }
    let ub = UncertaintyBox { params: vec![ParamRange::Uncertain(Interval::new(10.0,12.0)),ParamRange::Uncertain(Interval::new(10.0,12.0)),ParamRange::Uncertain(Interval::new(0.4,0.5)),ParamRange::Uncertain(Interval::new(0.4,0.5)),ParamRange::Certain(0.3),ParamRange::Certain(0.3),ParamRange::Certain(9.8)], joint_limits: vec![None, None]};
    let p = build_polytope(&pool, &m.a, &ub, &PolytopeOptions::default()).unwrap();
    let t = p.render_text();
    println!("{}", &t[..t.len().min(3000)]);
    println!("{:?}", check_positive_definite(&pool, &m.a, &ub, &PdOptions::default()));

    let mut pool = ExprPool::new();
    let m3 = planar_rod_arm(&mut pool, 3).unwrap();
    for e in m3.a.entries() { println!("A3: {}", pool.display(*e)); }
    let sb = SampleBox::with_params(vec![Interval::new(1.0,2.0);10], 3);
    println!("{:?}", check_symmetric(&mut pool, &m3.a, &sb, &CheckOptions::default()));
    println!("{:?}", check_skew_symmetry(&mut pool, &m3.a, &m3.b, &sb, &CheckOptions::default()));
    let ub = UncertaintyBox { params: vec![ParamRange::Uncertain(Interval::new(1.0,2.0));10], joint_limits: vec![None;3]};
    match build_polytope(&pool, &m3.a, &ub, &PolytopeOptions::default()) { Ok(p) => { let t = p.render_text(); println!("{}", &t[..t.len().min(2500)]);}, Err(e) => println!("{e:?}") }
}
