# itmp plan for nav2: 8 poses (nav2_msgs/action/FollowWaypoints goal, geometry_msgs/PoseStamped),
# frame map, positions in metres (world units: mm), orientation a yaw about z facing along the path
# (the plan's heading at a pick-up or drop-off, and while a keep_clear load is held).
poses:
  # k=1 GoTo
  - header: {frame_id: map}
    pose:
      position: {x: 3.7, y: -1.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.064529, w: 0.997916}
  # k=2 PickUp object 1; task PickUp[1]
  - header: {frame_id: map}
    pose:
      position: {x: 3.7, y: -1.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
  # k=3 GoTo
  - header: {frame_id: map}
    pose:
      position: {x: 3.7, y: 4.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.707107, w: 0.707107}
  # k=4 GoTo
  - header: {frame_id: map}
    pose:
      position: {x: -4.3, y: 4.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 1.0, w: 0.0}
  # k=5 DropOff object 1; task DropOff[1, (-4000, 4000)]
  - header: {frame_id: map}
    pose:
      position: {x: -4.3, y: 4.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
  # k=6 GoTo
  - header: {frame_id: map}
    pose:
      position: {x: 3.25, y: 4.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
  # k=7 GoTo
  - header: {frame_id: map}
    pose:
      position: {x: 3.25, y: -2.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: -0.707107, w: 0.707107}
  # k=8 GoTo; task GoHome
  - header: {frame_id: map}
    pose:
      position: {x: -4.0, y: -2.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 1.0, w: 0.0}
