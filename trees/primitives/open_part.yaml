# Primitive Open_<part>() of a primitive plan: open the articulated part ``select`` picks
# (top, bottom, left, right, nearest, any) by ``slide`` m or ``swing`` deg, let go and go home,
# as trees/open_drawer.yaml does (three attempts that re-perceive, then a safe stop).  Until the
# affordance memory exists (issue 17) this is the generic skill, not a retrieved demonstration.
subtree: primitive_open
params: [select, slide, swing]
tree:
  sequence:
    name: open and go home
    children:
      - fallback:
          name: open or abort
          children:
            - retry:
                times: 3
                name: attempts
                child:
                  sequence:
                    name: attempt
                    children:
                      - include: {file: ../subtrees/safe_retreat.yaml, name: start safe}
                      - retry:
                          times: 3
                          name: perceive
                          child:
                            skill: detect_part
                            in: {select: select, joint: "'auto'"}
                            out: {part: part}
                      - skill: updatePartScene
                        in: {part: part}
                      - action: grasp(part, gripper, home, pose2, traj1)
                      - action: openArticulated(part, gripper, pose2, pose3, traj2, slide, swing)
            - sequence:
                name: abort unopened
                children:
                  - fallback:
                      children:
                        - retry:
                            times: 2
                            child: {include: {file: ../subtrees/safe_retreat.yaml}}
                        - wait: 0
                  - skill: abort
                    in: {message: "'the plan could not open the part'"}
      - fallback:
          name: let go and go home
          children:
            - sequence:
                children:
                  - fallback:
                      name: back off the handle
                      children:
                        - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.08)
                        - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.04)
                  - action: moveTo(gripper, pose4, home, traj4)
            - retry:
                times: 3
                name: retreat home
                child: {include: {file: ../subtrees/safe_retreat.yaml}}
