# libmocap camera rig (docs/sequence_format.md); matrices are row-major, a_from_b
fps: 30
cameras:
  - name: cam0
    depth:
      width: 32
      height: 24
      fx: 29
      fy: 29
      cx: 15.5
      cy: 11.5
      distortion: [0.01, 0, 0, 0, 0]
      scale: 0.001
    color:
      registered: true
    world_from_camera:
      - [0.7071067811865475, 0, -0.7071067811865476, 1.7678]
      - [0, -1, -0, 1]
      - [-0.7071067811865476, -0, -0.7071067811865475, 1.7678]
      - [0, 0, 0, 1]
  - name: cam1
    depth:
      width: 32
      height: 24
      fx: 29
      fy: 29
      cx: 15.5
      cy: 11.5
      distortion: [0, 0, 0, 0, 0]
      scale: 0.001
    world_from_camera:
      - [0.7071067811865475, 0, 0.7071067811865476, -1.7678]
      - [0, -1, 0, 1]
      - [0.7071067811865476, 0, -0.7071067811865475, 1.7678]
      - [0, 0, 0, 1]
