# One attempt at opening the door (trees/open_door.yaml): from a safe pose, perceive the handle
# and the door, put them in the planning scene, grasp, turn the lever, pull the door and
# re-sense where it stands.
subtree: door_attempt
tree:
  sequence:
    name: attempt
    children:
      - include: {file: safe_retreat.yaml, name: start safe}
      - retry:
          times: 3
          name: perceive
          child: {skill: detect_handle, out: {handle: handle, door: door}}
      - skill: updatePlanningScene
        in: {door: door, handle: handle}
      - action: grasp(handle, gripper, home, pose2, traj1)
      - action: turn(handle, gripper, pose2, pose3, traj2, 45)
      - action: pull(door, handle, gripper, pose3, pose4, traj3, 25)
      - fallback:
          name: re-sense the door after the pull
          children:
            - skill: senseDoor
              out: {door_now: door_now, angle: door_angle}
            - wait: 0
