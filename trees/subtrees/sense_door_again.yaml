# Sense the hinged door ``part`` where it stands now and put it in the planning scene: sensePart
# from the last estimate (a safe retreat clears the world model, and a door a few degrees ajar
# detected afresh would look closed), or find_open_door.yaml when it is not seen again.
subtree: sense_door_again
params: []
tree:
  sequence:
    children:
      - fallback:
          name: sense the door again
          children:
            - skill: sensePart       # where the last attempt left it
              in: {part: part}
              out: {part_now: part}
            - retry:
                times: 2
                child: {include: {file: find_open_door.yaml}}
      - skill: updatePartScene
        in: {part: part}
