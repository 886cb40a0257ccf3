//! The separation rules, as pure functions over plain data: the agents as last heard and what
//! their tasks ask ([`fleet`]), the columns of air reserved over UAV work points ([`columns`]),
//! where a lost UAV may be ([`lost`]), the ways UAVs will fly ([`flown`]), where a UAV that gives
//! way waits ([`waiting`]), and who gives way to whom ([`give_way`]). The station
//! ([`super::supervise`]) gathers the data each tick, calls these, and acts on the answers.
//!
//! Nothing here reads or changes the station itself; the rules depend on one another only in the
//! order fleet, lost, columns, flown, waiting, give way.

pub mod columns;
pub mod fleet;
pub mod flown;
pub mod give_way;
pub mod lost;
pub mod waiting;
