use handwheel::model::car::CarModel;
fn main() {
    let c = CarModel::paper().unwrap();
    println!(
        "ratio at centre {:.4}, rack m/rad {:.6}",
        c.steering_ratio_at_centre(),
        c.rack_m_per_rad
    );
    println!(
        "residual front {:e} rear {:e}",
        c.front_table.max_closure_residual_m(),
        c.rear_table.max_closure_residual_m()
    );
    for z in [-0.06, -0.03, 0.0, 0.03, 0.06] {
        let f = c.front_table.at(z, 0.0);
        let r = c.rear_table.at(z, 0.0);
        println!("travel {z:+.2}: front toe {:+.3} deg camber {:+.3} deg cy {:.4} rc {:.4} | rear toe {:+.3} camber {:+.3} cy {:.4} rc {:.4}",
            f.steer_rad.to_degrees(), f.camber_rad.to_degrees(), f.contact_y_m, f.roll_centre_height_m,
            r.steer_rad.to_degrees(), r.camber_rad.to_degrees(), r.contact_y_m, r.roll_centre_height_m);
    }
    let f = c.front_table.at(0.0, 0.0);
    println!(
        "kp axis {:?} ground {:?} contact {:?}",
        f.kingpin_axis, f.kingpin_ground, f.contact
    );
    for th in [-90.0f64, -40.0, -10.0, 10.0, 40.0, 90.0] {
        let (l, r) = c.road_wheel_angles(th.to_radians());
        println!("sw {th}: left {:.3} right {:.3}", l.to_degrees(), r.to_degrees());
    }
}
