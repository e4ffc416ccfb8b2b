# Open the door from a goal: the planner (unified-planning + pyperplan) finds the actions of
# domains/adl.yaml -- perceiveDoor, grasp, turn, pull, returnHandle, letGo -- and the plan:
# node replans from re-sensed state when a step fails (up to 3 times), then stops, reported.
# The hand-written counterpart is open_door.yaml; benchmarks compare the two on the same seeds.
task: open_door_planned
description: Open the door by planning from the goal, replanning when the world disagrees.
triggers: ["plan how to open the door", "open the door by planning"]
domain: ../domains/adl.yaml
world: ../worlds/door.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open door safely (planned)
    child:
      plan:
        goal: [DoorOpen(door), not Turned(handle), Empty(gripper), At(gripper, home)]
        replans: 3
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
