fps: 30
cameras:
  - name: cam0
    depth: {width: 32, height: 24, fx: 29, fy: 29, cx: 15.5, cy: 11.5, distortion: [0.01, 0, 0, 0, 0]}
    color: {registered: true}
    world_from_camera:
      - [0.7071, 0, -0.7071, 1.7678]
      - [0, -1, 0, 1]
      - [-0.7071, 0, -0.7071, 1.7678]
      - [0, 0, 0, 1]
  - name: cam1
    depth: {width: 32, height: 24, fx: 29, fy: 29, cx: 15.5, cy: 11.5}
    world_from_camera:
      - [0.7071, 0, 0.7071, -1.7678]
      - [0, -1, 0, 1]
      - [0.7071, 0, -0.7071, 1.7678]
      - [0, 0, 0, 1]
