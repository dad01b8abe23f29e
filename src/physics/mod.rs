//! Physics: the single home of each equation — bodies and small-angle kinematics, suspension
//! elements, wheel–rail creep, gas flow, pneumatic and hydraulic actuators — each with its
//! linearisation next to its nonlinear form.
pub mod creep;
pub mod cylinder;
pub mod flow_valve;
pub mod gas;
pub mod hydraulic;
pub mod kinematics;
pub mod pneumatic;
pub mod pwm_valve;
pub mod valve;
