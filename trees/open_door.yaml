# Open the door: perceive the handle, grasp it, turn it past the latch, pull the door open,
# let go and go home.  The thesis (ch. 5.2.1) stopped after `turn`; `pull` and `release` go on.
#
# Recovery is part of the tree (issue 6):
# - every attempt starts from a safe pose (subtrees/safe_retreat.yaml: let go, back off, plan
#   home from where the arm is), so a failed grasp, a slip, a collision or a stalled joint is
#   retried with fresh perception and fresh plans (re-perceive, replan, re-grasp);
# - perception is retried on its own (a camera dropout, nothing found);
# - after the pull and after letting go the door is re-sensed in the depth image (senseDoor:
#   its plane about the perceived hinge) and the planning scene's door and handle are moved to
#   where it stands, before any motion near it (the way home is planned around the real door);
# - once the door is open, letting go falls back to a plain retreat home;
# - on a base that drives (a wheelchair with a drive: section), attempts that failed because
#   the task is out of reach from where it stands are followed by a base placement search
#   (isBasePlacementPossible: it fails at once on a fixed mount, and when the task is feasible
#   from here, i.e. the attempts failed for another reason), a drive there (driveBase) and
#   three more attempts, with fresh perception;
# - each phase aborts with its own reason: when the attempts run out, the arm retreats and
#   the task aborts as "the door could not be opened"; once the door is open, a way home that
#   fails every retreat aborts as "returning home failed after the door was opened";
# - `cleanup` guarantees, whatever happens (also on a stop or a watchdog halt), that the
#   gripper ends open and the allowed-collision set empty.
task: open_door
description: Open a lever-handle door towards the robot by at least 20 degrees.
triggers: ["open the door", "open door", "please open the door", "door"]
domain: ../domains/adl.yaml
world: ../worlds/door.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open door safely
    child:
      sequence:
        name: open door and go home
        children:
          - fallback:
              name: open door or abort
              children:
                - retry:
                    times: 3
                    name: attempts
                    child: {include: {file: subtrees/door_attempt.yaml}}
                - sequence:
                    name: reposition the base and try again
                    children:
                      - skill: isBasePlacementPossible
                        in: {obj: handle}
                        out: {base: base}
                      - include: {file: subtrees/safe_retreat.yaml, name: safe before driving}
                      - action: driveBase(gripper, base)
                      - retry:
                          times: 3
                          name: attempts after driving
                          child: {include: {file: subtrees/door_attempt.yaml}}
                - sequence:
                    name: abort unopened
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the door could not be opened'"}
          - fallback:
              name: go home or abort
              children:
                - fallback:
                    name: let go and go home
                    children:
                      - sequence:
                          name: let go
                          children:
                            - action: returnHandle(handle, gripper, pose4, pose5, traj4)
                            - action: release(handle, gripper, pose5, pose6, traj5)
                            - fallback:
                                name: re-sense the door after release
                                children:
                                  - skill: senseDoor
                                    out: {door_now: door_now, angle: door_angle}
                                  - wait: 0
                            - action: moveTo(gripper, pose6, home, traj6)
                      - retry:
                          times: 3
                          name: retreat home
                          child: {include: {file: subtrees/safe_retreat.yaml}}
                - skill: abort
                  in: {message: "'returning home failed after the door was opened'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
