# expect: 5:11: object 'm': data file 'no-such-volume.nii.gz' not found (searched:
objects:
  m:
    type: volume
    file: no-such-volume.nii.gz
scene: m
