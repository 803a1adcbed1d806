//! Physics of the two vehicles: each file is one component with its parameter struct and its
//! equations as small pure functions (house style R1, R5).

pub mod auv;
pub mod body_lift;
pub mod hull;
pub mod lift_drag;
pub mod lighthill;
pub mod motor;
pub mod parts;
pub mod propeller;
pub mod propeller_vehicle;
pub mod rudder;
pub mod servo;
pub mod tail;
pub mod tail_mass;
pub mod tail_resistive;
pub mod tendon;
pub mod tendon_vehicle;
pub mod vehicle;
