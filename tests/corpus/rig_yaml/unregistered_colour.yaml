fps: 30
cameras:
  - name: k1
    depth:
      width: 640
      height: 480
      fx: 580
      fy: 580
      cx: 319.5
      cy: 239.5
      scale: 0.0001
    color:
      registered: false
      width: 1280
      height: 1024
      fx: 1050
      fy: 1050
      cx: 639.5
      cy: 511.5
      distortion: [0.1, -0.2, 0, 0, 0]
      depth_from_color: [1, 0, 0, -0.025, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
  - name: k2
