//! Reading MoveIt SRDF files: planning groups (with their chain's base and tip), named group
//! states, and the link pairs whose collisions are disabled.
//!
//! What is read:
//! - `<group name>` with its `<chain base_link tip_link/>`, `<joint name/>`, `<link name/>` and
//!   `<group name/>` (subgroup) members, by name. Only a group with exactly one chain gives a
//!   base and a tip.
//! - `<group_state name group>` with `<joint name value/>`; a value is a space-separated list of
//!   numbers (one for a revolute or prismatic joint; multi-DOF joints have several, which a serial
//!   chain never uses).
//! - `<disable_collisions link1 link2 [reason]/>`, less the pairs an `<enable_collisions>` lists
//!   again (as in MoveIt, where an enabled pair is checked whatever disabled it).
//!
//! `end_effector`, `virtual_joint`, `passive_joint`, `link_sphere_approximation` and
//! `disable_default_collisions` are skipped (the last one is conservative to skip: the pairs it
//! would exempt stay checked). Any other element is an error, so a misspelt
//! `<disable_colisions>` is reported rather than silently ignored.
//!
//! The reader is a streaming pass (quick-xml's event reader, no recursion), linear in the text.
//! Errors name the file, the line and the element or attribute.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};

use super::RobotError;

/// A planning group's kinematic chain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SrdfChain {
    /// The `<chain base_link>`: the chain's first link.
    pub base_link: String,
    /// The `<chain tip_link>`: the chain's last link.
    pub tip_link: String,
}

/// A `<group>`: its members by name.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SrdfGroup {
    /// The group's `name`, as a scenario's `group` refers to it.
    pub name: String,
    /// Its `<chain>` elements, in file order.
    pub chains: Vec<SrdfChain>,
    /// Its `<joint name>` members, in file order.
    pub joints: Vec<String>,
    /// Its `<link name>` members, in file order.
    pub links: Vec<String>,
    /// Its `<group name>` members (other groups it includes), in file order.
    pub subgroups: Vec<String>,
}

impl SrdfGroup {
    /// The group's chain, when it has exactly one.
    pub fn chain(&self) -> Option<&SrdfChain> {
        match self.chains.as_slice() {
            [c] => Some(c),
            _ => None,
        }
    }
}

/// A `<group_state>`: joint values by joint name, each a list (one value for a single-DOF joint).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroupState {
    /// The state's `name`, such as `home` or `ready`.
    pub name: String,
    /// The `group` it sets joint values for.
    pub group: String,
    /// Each `<joint name value>`, the value split on whitespace: radians (metres for prismatic).
    pub joints: BTreeMap<String, Vec<f64>>,
}

/// A `<disable_collisions>` pair, as written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DisabledPair {
    /// The first link's name (`link1`).
    pub link1: String,
    /// The second link's name (`link2`).
    pub link2: String,
    /// `reason`, when given (`Adjacent`, `Never`, `Default`, `User`, ...).
    pub reason: Option<String>,
}

/// What an SRDF file says, and where it came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Srdf {
    /// The SRDF file this was read from; errors about its content name it.
    pub path: PathBuf,
    /// The `<group>` elements, in file order.
    pub groups: Vec<SrdfGroup>,
    /// The `<group_state>` elements, in file order.
    pub states: Vec<GroupState>,
    /// Disabled pairs, less those an `<enable_collisions>` lists again.
    pub disabled: Vec<DisabledPair>,
}

/// Elements the reader knows and skips, with all they hold.
const SKIPPED: [&str; 5] = [
    "end_effector",
    "virtual_joint",
    "passive_joint",
    "link_sphere_approximation",
    "disable_default_collisions",
];

impl Srdf {
    /// Reads the SRDF at `path`.
    pub fn from_file(path: &Path) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str(&text, path)
    }

    /// Reads SRDF text; `path` names it in errors.
    pub fn from_str(text: &str, path: &Path) -> Result<Self, RobotError> {
        let mut p = Parser::new(text, path);
        let mut srdf = p.read()?;
        p.check(&srdf)?;
        srdf.path = path.to_path_buf();
        Ok(srdf)
    }

    /// The group named `name`.
    pub fn group(&self, name: &str) -> Option<&SrdfGroup> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// The state `name` of group `group`.
    pub fn state(&self, group: &str, name: &str) -> Option<&GroupState> {
        self.states
            .iter()
            .find(|s| s.group == group && s.name == name)
    }

    /// The names of the states of group `group`, in file order.
    pub fn state_names(&self, group: &str) -> Vec<&str> {
        (self.states.iter())
            .filter(|s| s.group == group)
            .map(|s| s.name.as_str())
            .collect()
    }

    /// The group to plan for: `chosen` when given (it must exist), else the only group with a
    /// chain; `None` when no group has one and none is chosen.
    pub fn planning_group(&self, chosen: Option<&str>) -> Result<Option<&SrdfGroup>, RobotError> {
        let names = || {
            (self.groups.iter())
                .map(|g| format!("'{}'", g.name))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let err = |message: String| RobotError::Srdf {
            path: self.path.clone(),
            message,
        };
        if let Some(name) = chosen {
            return self.group(name).map(Some).ok_or_else(|| {
                err(format!(
                    "no group named '{name}' (the file defines: {})",
                    names()
                ))
            });
        }
        let with_chain: Vec<&SrdfGroup> =
            self.groups.iter().filter(|g| g.chain().is_some()).collect();
        match with_chain.as_slice() {
            [] => Ok(None),
            [g] => Ok(Some(g)),
            many => Err(err(format!(
                "{} groups have a chain ({}); choose one with robot.group",
                many.len(),
                (many.iter())
                    .map(|g| format!("'{}'", g.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// The values of state `name` of `group` for `joints` (in that order). A joint of the chain
    /// the state does not set, or sets to several values, is an error naming the file and the
    /// state; joints of the state outside the chain (a gripper's, say) are left out.
    pub fn state_config(
        &self,
        group: &str,
        name: &str,
        joints: &[&str],
    ) -> Result<Vec<f64>, RobotError> {
        let err = |message: String| RobotError::Srdf {
            path: self.path.clone(),
            message,
        };
        let state = self.state(group, name).ok_or_else(|| {
            let known = self.state_names(group);
            err(format!(
                "group '{group}' has no state named '{name}' (its states: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ))
        })?;
        joints
            .iter()
            .map(|&j| match state.joints.get(j).map(Vec::as_slice) {
                Some([v]) => Ok(*v),
                Some(vs) => Err(err(format!(
                    "state '{name}' gives joint '{j}' {} values; a chain joint takes one",
                    vs.len()
                ))),
                None => Err(err(format!(
                    "state '{name}' of group '{group}' does not set joint '{j}' of the chain"
                ))),
            })
            .collect()
    }
}

/// What [`Parser::next`] finds.
enum Item<'a> {
    /// A start tag at byte `pos`; `empty` when the element closes itself.
    Open {
        pos: usize,
        tag: BytesStart<'a>,
        empty: bool,
    },
    /// An end tag.
    Close,
    /// The end of the text, at byte `pos`.
    Eof { pos: usize },
}

struct Parser<'a> {
    reader: quick_xml::Reader<&'a [u8]>,
    text: &'a str,
    path: &'a Path,
    /// Where each group and each state starts, for the checks made after the pass.
    group_starts: Vec<usize>,
    state_starts: Vec<usize>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let mut reader = quick_xml::Reader::from_str(text);
        let config = reader.config_mut();
        config.check_end_names = true;
        config.expand_empty_elements = false;
        Self {
            reader,
            text,
            path,
            group_starts: Vec::new(),
            state_starts: Vec::new(),
        }
    }

    /// An error at byte `pos`: its line is counted once, as the error ends the reading.
    fn error(&self, pos: usize, message: impl Into<String>) -> RobotError {
        let pos = pos.min(self.text.len());
        RobotError::SrdfSyntax {
            path: self.path.to_path_buf(),
            line: 1 + self.text.as_bytes()[..pos]
                .iter()
                .filter(|&&c| c == b'\n')
                .count(),
            message: message.into(),
        }
    }

    /// The next tag or the end (text, comments and declarations are stepped over).
    fn next(&mut self) -> Result<Item<'a>, RobotError> {
        loop {
            let pos = self.reader.buffer_position() as usize;
            let event = self.reader.read_event().map_err(|e| {
                let at = self.reader.error_position() as usize;
                self.error(at, format!("not valid XML: {e}"))
            })?;
            match event {
                Event::Start(tag) => {
                    return Ok(Item::Open {
                        pos,
                        tag,
                        empty: false,
                    });
                }
                Event::Empty(tag) => {
                    return Ok(Item::Open {
                        pos,
                        tag,
                        empty: true,
                    });
                }
                Event::End(_) => return Ok(Item::Close),
                Event::Eof => return Ok(Item::Eof { pos }),
                _ => {}
            }
        }
    }

    fn read(&mut self) -> Result<Srdf, RobotError> {
        let mut srdf = Srdf::default();
        match self.next()? {
            Item::Open { tag, empty, .. } if tag.local_name().as_ref() == b"robot" => {
                if empty {
                    return Ok(srdf);
                }
            }
            Item::Open { pos, tag, .. } => {
                let name = String::from_utf8_lossy(tag.local_name().as_ref()).to_string();
                return Err(self.error(
                    pos,
                    format!("not an SRDF: the root element is <{name}>, not <robot>"),
                ));
            }
            // an end tag first is an error of the XML reader's
            Item::Close | Item::Eof { .. } => {
                return Err(self.error(0, "not an SRDF: the file has no elements"));
            }
        }
        let mut enabled = BTreeSet::new();
        loop {
            let (pos, e, empty) = match self.next()? {
                Item::Close => break,
                Item::Eof { pos } => {
                    return Err(self.error(pos, "the file ends before </robot>"));
                }
                Item::Open { pos, tag, empty } => (pos, tag, empty),
            };
            let name = String::from_utf8_lossy(e.local_name().as_ref()).to_string();
            match name.as_str() {
                "group" => {
                    self.group_starts.push(pos);
                    let g = self.group(&e, pos, empty)?;
                    srdf.groups.push(g);
                }
                "group_state" => {
                    self.state_starts.push(pos);
                    let s = self.group_state(&e, pos, empty)?;
                    srdf.states.push(s);
                }
                "disable_collisions" => {
                    let (link1, link2) = self.pair(&e, pos, &name)?;
                    let reason = self.attr(&e, pos, &name, "reason")?;
                    self.skip_children(pos, &name, empty)?;
                    srdf.disabled.push(DisabledPair {
                        link1,
                        link2,
                        reason,
                    });
                }
                "enable_collisions" => {
                    let (a, b) = self.pair(&e, pos, &name)?;
                    self.skip_children(pos, &name, empty)?;
                    enabled.insert(ordered(a, b));
                }
                n if SKIPPED.contains(&n) => self.skip_children(pos, &name, empty)?,
                _ => {
                    return Err(self.error(
                        pos,
                        format!(
                            "unknown element <{name}> (an SRDF holds group, group_state, \
                             disable_collisions, enable_collisions, {})",
                            SKIPPED.join(", ")
                        ),
                    ));
                }
            }
        }
        srdf.disabled
            .retain(|p| !enabled.contains(&ordered(p.link1.clone(), p.link2.clone())));
        Ok(srdf)
    }

    /// An attribute's value, `None` when absent.
    fn attr(
        &self,
        e: &BytesStart,
        pos: usize,
        element: &str,
        key: &str,
    ) -> Result<Option<String>, RobotError> {
        for a in e.attributes() {
            let a =
                a.map_err(|err| self.error(pos, format!("<{element}>: bad attribute: {err}")))?;
            if a.key.local_name().as_ref() == key.as_bytes() {
                let v = a.unescape_value().map_err(|err| {
                    self.error(pos, format!("<{element}> attribute '{key}': {err}"))
                })?;
                return Ok(Some(v.into_owned()));
            }
        }
        Ok(None)
    }

    /// A required, non-empty attribute.
    fn required(
        &self,
        e: &BytesStart,
        pos: usize,
        element: &str,
        key: &str,
    ) -> Result<String, RobotError> {
        match self.attr(e, pos, element, key)? {
            Some(v) if !v.trim().is_empty() => Ok(v.trim().to_string()),
            Some(_) => Err(self.error(pos, format!("<{element}> attribute '{key}' is empty"))),
            None => Err(self.error(pos, format!("<{element}> has no '{key}' attribute"))),
        }
    }

    fn pair(
        &self,
        e: &BytesStart,
        pos: usize,
        element: &str,
    ) -> Result<(String, String), RobotError> {
        Ok((
            self.required(e, pos, element, "link1")?,
            self.required(e, pos, element, "link2")?,
        ))
    }

    /// Steps over everything inside an element that was not self-closing.
    fn skip_children(&mut self, pos: usize, element: &str, empty: bool) -> Result<(), RobotError> {
        if empty {
            return Ok(());
        }
        let mut depth = 1usize;
        while depth > 0 {
            match self.next()? {
                Item::Open { empty: false, .. } => depth += 1,
                Item::Open { empty: true, .. } => {}
                Item::Close => depth -= 1,
                Item::Eof { .. } => {
                    return Err(self.error(pos, format!("<{element}> is never closed")));
                }
            }
        }
        Ok(())
    }

    /// The children of a non-empty element, one at a time: `None` at its end tag.
    fn child(
        &mut self,
        parent_pos: usize,
        parent: &str,
    ) -> Result<Option<(usize, BytesStart<'a>, bool)>, RobotError> {
        match self.next()? {
            Item::Close => Ok(None),
            Item::Eof { .. } => Err(self.error(parent_pos, format!("<{parent}> is never closed"))),
            Item::Open { pos, tag, empty } => Ok(Some((pos, tag, empty))),
        }
    }

    fn group(&mut self, e: &BytesStart, pos: usize, empty: bool) -> Result<SrdfGroup, RobotError> {
        let mut g = SrdfGroup {
            name: self.required(e, pos, "group", "name")?,
            ..SrdfGroup::default()
        };
        if empty {
            return Ok(g);
        }
        while let Some((cpos, c, cempty)) = self.child(pos, "group")? {
            let name = String::from_utf8_lossy(c.local_name().as_ref()).to_string();
            match name.as_str() {
                "chain" => g.chains.push(SrdfChain {
                    base_link: self.required(&c, cpos, "chain", "base_link")?,
                    tip_link: self.required(&c, cpos, "chain", "tip_link")?,
                }),
                "joint" => g.joints.push(self.required(&c, cpos, "joint", "name")?),
                "link" => g.links.push(self.required(&c, cpos, "link", "name")?),
                "group" => g.subgroups.push(self.required(&c, cpos, "group", "name")?),
                _ => {
                    return Err(self.error(
                        cpos,
                        format!(
                            "group '{}': unknown element <{name}> (a group holds chain, joint, \
                             link and group)",
                            g.name
                        ),
                    ));
                }
            }
            self.skip_children(cpos, &name, cempty)?;
        }
        Ok(g)
    }

    fn group_state(
        &mut self,
        e: &BytesStart,
        pos: usize,
        empty: bool,
    ) -> Result<GroupState, RobotError> {
        let mut s = GroupState {
            name: self.required(e, pos, "group_state", "name")?,
            group: self.required(e, pos, "group_state", "group")?,
            joints: BTreeMap::new(),
        };
        if empty {
            return Ok(s);
        }
        while let Some((cpos, c, cempty)) = self.child(pos, "group_state")? {
            let name = String::from_utf8_lossy(c.local_name().as_ref()).to_string();
            if name != "joint" {
                return Err(self.error(
                    cpos,
                    format!(
                        "group_state '{}': unknown element <{name}> (a state holds joints)",
                        s.name
                    ),
                ));
            }
            let joint = self.required(&c, cpos, "joint", "name")?;
            let text = self.required(&c, cpos, "joint", "value")?;
            let values = self.values(cpos, &s.name, &joint, &text)?;
            if s.joints.insert(joint.clone(), values).is_some() {
                return Err(self.error(
                    cpos,
                    format!("group_state '{}' sets joint '{joint}' twice", s.name),
                ));
            }
            self.skip_children(cpos, &name, cempty)?;
        }
        Ok(s)
    }

    /// A joint value: finite numbers separated by spaces.
    fn values(
        &self,
        pos: usize,
        state: &str,
        joint: &str,
        text: &str,
    ) -> Result<Vec<f64>, RobotError> {
        text.split_whitespace()
            .map(|t| match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(self.error(
                    pos,
                    format!(
                        "group_state '{state}' joint '{joint}': value '{text}' is not a list of \
                         finite numbers"
                    ),
                )),
            })
            .collect()
    }

    /// Checks across elements: unique names, and references to groups that exist.
    fn check(&self, srdf: &Srdf) -> Result<(), RobotError> {
        let mut groups = BTreeSet::new();
        for (g, &pos) in srdf.groups.iter().zip(&self.group_starts) {
            if !groups.insert(g.name.as_str()) {
                return Err(self.error(pos, format!("two groups are named '{}'", g.name)));
            }
        }
        for (g, &pos) in srdf.groups.iter().zip(&self.group_starts) {
            if let Some(s) = g.subgroups.iter().find(|s| !groups.contains(s.as_str())) {
                return Err(self.error(
                    pos,
                    format!(
                        "group '{}' includes group '{s}', which the file does not define",
                        g.name
                    ),
                ));
            }
        }
        let mut states = BTreeSet::new();
        for (s, &pos) in srdf.states.iter().zip(&self.state_starts) {
            if !groups.contains(s.group.as_str()) {
                return Err(self.error(
                    pos,
                    format!(
                        "group_state '{}' is for group '{}', which the file does not define",
                        s.name, s.group
                    ),
                ));
            }
            if !states.insert((s.group.as_str(), s.name.as_str())) {
                return Err(self.error(
                    pos,
                    format!("group '{}' has two states named '{}'", s.group, s.name),
                ));
            }
        }
        Ok(())
    }
}

/// A pair in a fixed order, so that (a, b) and (b, a) are one.
fn ordered(a: String, b: String) -> (String, String) {
    if a <= b { (a, b) } else { (b, a) }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: &str = r#"<?xml version="1.0"?>
<!-- a comment -->
<robot name="arm">
    <virtual_joint name="fixed_base" type="fixed" parent_frame="world" child_link="base"/>
    <group name="arm">
        <chain base_link="base" tip_link="tool"/>
    </group>
    <group name="hand">
        <link name="finger"/>
        <joint name="finger_joint"/>
    </group>
    <group name="both"><group name="arm"/><group name="hand"/></group>
    <group_state name="home" group="arm">
        <joint name="j1" value="0.5"/>
        <joint name="j2" value="-1"/>
    </group_state>
    <group_state name="open" group="hand">
        <joint name="finger_joint" value="0.04"/>
    </group_state>
    <group_state name="parked" group="arm">
        <joint name="j1" value="0"/>
        <joint name="planar" value="1 2 0.5"/>
    </group_state>
    <end_effector name="ee" parent_link="tool" group="hand"><extra/></end_effector>
    <passive_joint name="p"/>
    <link_sphere_approximation link="base"><sphere center="0 0 0" radius="0.1"/></link_sphere_approximation>
    <disable_collisions link1="base" link2="l1" reason="Adjacent"/>
    <disable_collisions link1="l1" link2="tool" reason="Never"/>
    <disable_collisions link1="l2" link2="tool"/>
    <enable_collisions link1="tool" link2="l2"/>
</robot>
"#;

    fn read(text: &str) -> Result<Srdf, String> {
        Srdf::from_str(text, Path::new("t.srdf")).map_err(|e| e.to_string())
    }

    #[test]
    fn reads_groups_states_and_pairs() {
        let s = read(ARM).unwrap();
        assert_eq!(s.groups.len(), 3);
        let arm = s.group("arm").unwrap();
        assert_eq!(
            arm.chain(),
            Some(&SrdfChain {
                base_link: "base".into(),
                tip_link: "tool".into()
            })
        );
        let hand = s.group("hand").unwrap();
        assert_eq!(hand.chain(), None);
        assert_eq!(hand.links, ["finger"]);
        assert_eq!(hand.joints, ["finger_joint"]);
        assert_eq!(s.group("both").unwrap().subgroups, ["arm", "hand"]);
        assert_eq!(s.state_names("arm"), ["home", "parked"]);
        assert_eq!(
            s.state("arm", "parked").unwrap().joints["planar"],
            [1.0, 2.0, 0.5]
        );
        // the enabled pair is taken out, whichever way round it is written
        let pairs: Vec<_> = (s.disabled.iter())
            .map(|p| (p.link1.as_str(), p.link2.as_str(), p.reason.as_deref()))
            .collect();
        assert_eq!(
            pairs,
            [
                ("base", "l1", Some("Adjacent")),
                ("l1", "tool", Some("Never"))
            ]
        );
    }

    #[test]
    fn the_planning_group_is_the_chosen_one_or_the_only_chain() {
        let s = read(ARM).unwrap();
        assert_eq!(s.planning_group(None).unwrap().unwrap().name, "arm");
        assert_eq!(
            s.planning_group(Some("hand")).unwrap().unwrap().name,
            "hand"
        );
        let e = s.planning_group(Some("legs")).unwrap_err().to_string();
        assert!(
            e.contains("t.srdf") && e.contains("'legs'") && e.contains("'arm', 'hand', 'both'"),
            "{e}"
        );
        let two = ARM.replace(
            "<group name=\"hand\">",
            "<group name=\"hand\"><chain base_link=\"tool\" tip_link=\"finger\"/>",
        );
        let e = read(&two)
            .unwrap()
            .planning_group(None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2 groups have a chain ('arm', 'hand')") && e.contains("robot.group"),
            "{e}"
        );
        let none = read("<robot><group name=\"g\"><link name=\"a\"/></group></robot>").unwrap();
        assert!(none.planning_group(None).unwrap().is_none());
    }

    #[test]
    fn state_configs_follow_the_chain_and_name_what_is_wrong() {
        let s = read(ARM).unwrap();
        assert_eq!(
            s.state_config("arm", "home", &["j2", "j1"]).unwrap(),
            [-1.0, 0.5]
        );
        let e = s
            .state_config("arm", "away", &["j1"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.srdf") && e.contains("'away'") && e.contains("home, parked"),
            "{e}"
        );
        let e = s
            .state_config("arm", "parked", &["j1", "j2"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.srdf") && e.contains("'parked'") && e.contains("'j2'"),
            "{e}"
        );
        let e = s
            .state_config("arm", "parked", &["planar"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("3 values"), "{e}");
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_element() {
        let cases: [(&str, &str, &[&str]); 11] = [
            (
                "<robot>\n<group/>\n</robot>",
                "t.srdf:2:",
                &["<group>", "'name'"],
            ),
            (
                "<robot>\n\n<group name=\"g\"><chain base_link=\"a\"/></group></robot>",
                "t.srdf:3:",
                &["<chain>", "'tip_link'"],
            ),
            (
                "<robot>\n<disable_colisions link1=\"a\" link2=\"b\"/></robot>",
                "t.srdf:2:",
                &["unknown element <disable_colisions>"],
            ),
            (
                "<robot>\n<disable_collisions link1=\"a\"/></robot>",
                "t.srdf:2:",
                &["'link2'"],
            ),
            (
                "<robot><group name=\"g\"/>\n<group_state name=\"s\" group=\"g\">\n<joint name=\"j\" value=\"nan\"/></group_state></robot>",
                "t.srdf:3:",
                &["'s'", "'j'", "'nan'"],
            ),
            (
                "<robot><group name=\"g\"/>\n<group_state name=\"s\" group=\"g\">\n<joint name=\"j\" value=\"\"/></group_state></robot>",
                "t.srdf:3:",
                &["'value' is empty"],
            ),
            (
                "<robot><group name=\"g\"/>\n<group_state name=\"s\" group=\"h\"/></robot>",
                "t.srdf:2:",
                &["group 'h'"],
            ),
            (
                "<robot><group name=\"g\"/>\n<group name=\"g\"/></robot>",
                "t.srdf:2:",
                &["two groups", "'g'"],
            ),
            (
                "<robot>\n<group name=\"g\">",
                "t.srdf:2:",
                &["never closed"],
            ),
            (
                "<robot>\n<group name=\"g\"></robt></robot>",
                "t.srdf:2:",
                &["not valid XML"],
            ),
            ("\n<html/>", "t.srdf:2:", &["<html>", "not <robot>"]),
        ];
        for (text, at, says) in cases {
            let e = read(text).unwrap_err();
            assert!(e.starts_with(at), "{text:?}: {e}");
            for s in says {
                assert!(e.contains(s), "{text:?}: {e} lacks {s}");
            }
        }
        assert!(read("").unwrap_err().contains("no elements"));
        assert!(
            read("<robot>")
                .unwrap_err()
                .contains("ends before </robot>")
        );
    }

    #[test]
    fn deep_nesting_in_a_skipped_element_is_linear_and_safe() {
        let deep = format!(
            "<robot><end_effector name=\"e\">{}{}</end_effector></robot>",
            "<a>".repeat(50_000),
            "</a>".repeat(50_000)
        );
        assert!(read(&deep).unwrap().groups.is_empty());
    }
}
