# GarmentCode's design parameter space, one parameter per line.
#
# The same space as GarmentCode's assets/design_params/default.yaml (commit
# d449629, pygarment 2.0.2): the same parameter paths in the same order, with the
# same types, ranges, defaults and default probabilities. Only the layout and the
# comments are this project's. tests/test_design_space.py compares the two
# parameter by parameter whenever ../shared/reference is present.
#
# Each leaf:  type: bool | int | float | select | select_null
#             v:    the default value
#             range: [lo, hi] (inclusive) for int/float; the options otherwise
#                   (select_null may also be null, listed or not)
#             default_prob: chance of keeping v when sampling; absent = v is never
#                   kept on purpose, every value is drawn from the full range
# Nested groups make dotted paths: collar.component.style, left.sleeve.cuff.type.
# The order of the lines is the order in which the sampler draws.
#
# Most lengths and widths are fractions of a body measurement; angles are degrees.

design:

  # Which components make the garment (null = none of that kind).
  meta:
    upper:  {type: select_null, v: null, default_prob: 0.3, range: [FittedShirt, Shirt, null]}
    wb:     {type: select_null, v: null, default_prob: 0.5, range: [StraightWB, FittedWB, null]}
    bottom:
      type: select_null
      v: null
      default_prob: 0.3
      range: [SkirtCircle, AsymmSkirtCircle, GodetSkirt, Pants, Skirt2, SkirtManyPanels,
              PencilSkirt, SkirtLevels, null]

  waistband:
    waist: {type: float, v: 1.0, default_prob: 0.7, range: [1.0, 2.0]}
    width: {type: float, v: 0.2, default_prob: 0.5, range: [0.1, 1.0]}

  # The bodice (right side; the left side follows unless left.enable_asym).
  shirt:
    strapless: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
    length:    {type: float, v: 1.2,   default_prob: 0.7, range: [0.5, 3.5]}
    width:     {type: float, v: 1.05,  default_prob: 0.4, range: [1.0, 1.3]}
    flare:     {type: float, v: 1.0,   default_prob: 0.4, range: [0.7, 1.6]}

  # Neckline shapes of the front (f_) and back (b_) halves, and collar parts.
  collar:
    f_collar:
      type: select
      v: CircleNeckHalf
      default_prob: 0.4
      range: &necklines [CircleNeckHalf, CurvyNeckHalf, VNeckHalf, SquareNeckHalf,
                         TrapezoidNeckHalf, CircleArcNeckHalf, Bezier2NeckHalf]
    b_collar:     {type: select, v: CircleNeckHalf, default_prob: 0.8, range: *necklines}
    width:        {type: float, v: 0.2,   default_prob: 0.4, range: [-0.5, 1.0]}
    fc_depth:     {type: float, v: 0.4,   default_prob: 0.3, range: [0.3, 2.0]}
    bc_depth:     {type: float, v: 0.0,   default_prob: 0.4, range: [0.0, 2.0]}
    fc_angle:     {type: int,   v: 95,                       range: [70, 110]}
    bc_angle:     {type: int,   v: 95,                       range: [70, 110]}
    f_bezier_x:   {type: float, v: 0.3,   default_prob: 0.4, range: [0.05, 0.95]}
    f_bezier_y:   {type: float, v: 0.55,  default_prob: 0.4, range: [0.05, 0.95]}
    b_bezier_x:   {type: float, v: 0.15,  default_prob: 0.4, range: [0.05, 0.95]}
    b_bezier_y:   {type: float, v: 0.1,   default_prob: 0.4, range: [0.05, 0.95]}
    f_flip_curve: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
    b_flip_curve: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
    component:
      style:          {type: select_null, v: null, default_prob: 0.6,
                       range: [Turtle, SimpleLapel, Hood2Panels, null]}
      depth:          {type: int,   v: 7,                       range: [2, 8]}
      lapel_standing: {type: bool,  v: false,                   range: [true, false]}
      hood_depth:     {type: float, v: 1.0,   default_prob: 0.6, range: [1.0, 2.0]}
      hood_length:    {type: float, v: 1.0,   default_prob: 0.6, range: [1.0, 1.5]}

  sleeve:
    sleeveless:    {type: bool, v: true, default_prob: 0.7, range: [true, false]}
    armhole_shape:
      type: select
      v: ArmholeCurve
      default_prob: 0.7
      range: &armholes [ArmholeSquare, ArmholeAngle, ArmholeCurve]
    length:                {type: float, v: 0.3,   range: [0.1, 1.15]}
    connecting_width:      {type: float, v: 0.2,   default_prob: 0.6, range: [0.0, 2.0]}
    end_width:             {type: float, v: 1.0,   default_prob: 0.4, range: [0.2, 2.0]}
    sleeve_angle:          {type: int,   v: 10,    range: [10, 50]}
    opening_dir_mix:       {type: float, v: 0.1,   default_prob: 1.0, range: [-0.9, 0.8]}
    standing_shoulder:     {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
    standing_shoulder_len: {type: float, v: 5.0,   range: [4.0, 10.0]}
    connect_ruffle:        {type: float, v: 1.0,   default_prob: 0.4, range: [1.0, 2.0]}
    smoothing_coeff:       {type: float, v: 0.25,  default_prob: 0.8, range: [0.1, 0.4]}
    cuff:
      # no default_prob: the four options (null included) are equally likely
      type:           {type: select_null, v: null, range: &cuffs [CuffBand, CuffSkirt, CuffBandSkirt, null]}
      top_ruffle:     {type: float, v: 1.0, range: [1.0, 3.0]}
      cuff_len:       {type: float, v: 0.1, default_prob: 0.7, range: [0.05, 0.9]}
      skirt_fraction: {type: float, v: 0.5, default_prob: 0.5, range: [0.1, 0.9]}
      skirt_flare:    {type: float, v: 1.2, range: [1.0, 2.0]}
      skirt_ruffle:   {type: float, v: 1.0, default_prob: 0.3, range: [1.0, 1.5]}

  # The left side when it differs from the right (enable_asym). Not a copy of
  # the right-side groups: some defaults, ranges and probabilities differ.
  left:
    enable_asym: {type: bool, v: false, default_prob: 0.8, range: [true, false]}
    shirt:
      strapless: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
      width:     {type: float, v: 1.0,   default_prob: 0.4, range: [1.0, 1.3]}
      flare:     {type: float, v: 1.0,   default_prob: 0.4, range: [0.7, 1.6]}
    collar:
      f_collar:     {type: select, v: CircleNeckHalf, default_prob: 0.4, range: *necklines}
      b_collar:     {type: select, v: CircleNeckHalf, default_prob: 0.8, range: *necklines}
      width:        {type: float, v: 0.5,   default_prob: 0.4, range: [0.0, 1.0]}
      fc_angle:     {type: int,   v: 95,                       range: [70, 110]}
      bc_angle:     {type: int,   v: 95,                       range: [70, 110]}
      f_bezier_x:   {type: float, v: 0.5,   default_prob: 0.4, range: [0.05, 0.95]}
      f_bezier_y:   {type: float, v: 0.3,                      range: [0.05, 0.95]}
      b_bezier_x:   {type: float, v: 0.5,   default_prob: 0.4, range: [0.05, 0.95]}
      b_bezier_y:   {type: float, v: 0.3,                      range: [0.05, 0.95]}
      f_flip_curve: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
      b_flip_curve: {type: bool,  v: false, default_prob: 0.8, range: [true, false]}
    sleeve:
      sleeveless:            {type: bool,   v: true,         default_prob: 0.7, range: [true, false]}
      armhole_shape:         {type: select, v: ArmholeCurve, default_prob: 0.7, range: *armholes}
      length:                {type: float,  v: 0.3,   range: [0.1, 1.15]}
      connecting_width:      {type: float,  v: 0.2,   default_prob: 0.6, range: [0.0, 2.0]}
      end_width:             {type: float,  v: 1.0,   default_prob: 0.4, range: [0.2, 2.0]}
      sleeve_angle:          {type: int,    v: 10,    range: [10, 50]}
      opening_dir_mix:       {type: float,  v: 0.2,   default_prob: 1.0, range: [-0.9, 0.8]}
      standing_shoulder:     {type: bool,   v: false, default_prob: 0.8, range: [true, false]}
      standing_shoulder_len: {type: float,  v: 5.0,   range: [4.0, 10.0]}
      connect_ruffle:        {type: float,  v: 1.0,   default_prob: 0.4, range: [1.0, 2.0]}
      smoothing_coeff:       {type: float,  v: 0.25,  default_prob: 0.8, range: [0.1, 0.4]}
      cuff:
        type:           {type: select_null, v: null, range: *cuffs}
        top_ruffle:     {type: float, v: 1.0, range: [1.0, 2.0]}
        cuff_len:       {type: float, v: 0.1, default_prob: 0.7, range: [0.05, 0.9]}
        skirt_fraction: {type: float, v: 0.5, default_prob: 0.5, range: [0.1, 0.9]}
        skirt_flare:    {type: float, v: 1.2, range: [1.0, 2.0]}
        skirt_ruffle:   {type: float, v: 1.0, default_prob: 0.3, range: [1.0, 1.5]}

  # Skirt2 (also the base of GodetSkirt and SkirtLevels when they pick Skirt2).
  skirt:
    length:     {type: float, v: 0.2, range: [-0.2, 0.95]}
    rise:       {type: float, v: 1.0, default_prob: 0.3, range: [0.5, 1.0]}
    ruffle:     {type: float, v: 1.3, default_prob: 0.3, range: [1.0, 2.0]}
    bottom_cut: {type: float, v: 0.0, default_prob: 0.3, range: [0.0, 0.9]}
    flare:      {type: int,   v: 0,   default_prob: 0.5, range: [0, 20]}

  # SkirtCircle, AsymmSkirtCircle and SkirtManyPanels.
  flare-skirt:
    length: {type: float, v: 0.2,  range: [-0.2, 0.95]}
    rise:   {type: float, v: 1.0,  default_prob: 0.3, range: [0.5, 1.0]}
    suns:   {type: float, v: 0.75, range: [0.1, 1.95]}
    skirt-many-panels:
      n_panels:    {type: int, v: 4, range: [4, 15]}
      panel_curve: {type: select, v: 0, range: [-0.35, -0.25, -0.15, 0, 0.15, 0.25, 0.35, 0.45]}
    asymm:
      front_length: {type: float, v: 0.5, default_prob: 0.5, range: [0.1, 0.9]}
    cut:
      add:   {type: bool,  v: false, default_prob: 0.6, range: [true, false]}
      depth: {type: float, v: 0.5,   default_prob: 0.6, range: [0.05, 0.95]}
      width: {type: float, v: 0.1,   range: [0.05, 0.4]}
      place: {type: float, v: -0.5,  range: [-1.0, 1.0]}

  godet-skirt:
    base:          {type: select, v: PencilSkirt, default_prob: 0.7, range: [Skirt2, PencilSkirt]}
    insert_w:      {type: int,    v: 15, range: [10, 50]}
    insert_depth:  {type: int,    v: 20, range: [10, 50]}
    num_inserts:   {type: select, v: 4,  range: [4, 6, 8, 10, 12]}
    cuts_distance: {type: int,    v: 5,  range: [0, 10]}

  pencil-skirt:
    length:     {type: float, v: 0.4, range: [0.2, 0.95]}
    rise:       {type: float, v: 1.0, default_prob: 0.3, range: [0.5, 1.0]}
    flare:      {type: float, v: 1.0, default_prob: 0.3, range: [0.6, 1.5]}
    low_angle:  {type: int,   v: 0,   default_prob: 0.7, range: [-30, 30]}
    front_slit: {type: float, v: 0.0, default_prob: 0.4, range: [0.0, 0.9]}
    back_slit:  {type: float, v: 0.0, default_prob: 0.4, range: [0.0, 0.9]}
    left_slit:  {type: float, v: 0.0, default_prob: 0.6, range: [0.0, 0.9]}
    right_slit: {type: float, v: 0.0, default_prob: 0.6, range: [0.0, 0.9]}
    # default_prob 1: always null; the two side-cut shapes are never drawn
    style_side_cut: {type: select_null, v: null, default_prob: 1.0, range: [Sun, SIGGRAPH_logo]}

  levels-skirt:
    base:             {type: select, v: PencilSkirt, range: [Skirt2, PencilSkirt, SkirtCircle, AsymmSkirtCircle]}
    level:            {type: select, v: Skirt2,      range: [Skirt2, SkirtCircle, AsymmSkirtCircle]}
    num_levels:       {type: int,    v: 1,   range: [1, 5]}
    level_ruffle:     {type: float,  v: 1.0, range: [1.0, 1.7]}
    length:           {type: float,  v: 0.5, range: [0.2, 0.95]}
    rise:             {type: float,  v: 1.0, default_prob: 0.3, range: [0.5, 1.0]}
    base_length_frac: {type: float,  v: 0.5, range: [0.2, 0.8]}

  pants:
    length: {type: float, v: 0.3, range: [0.2, 0.9]}
    width:  {type: float, v: 1.0, default_prob: 0.5, range: [1.0, 1.5]}
    flare:  {type: float, v: 1.0, default_prob: 0.3, range: [0.5, 1.2]}
    rise:   {type: float, v: 1.0, default_prob: 0.3, range: [0.5, 1.0]}
    cuff:
      type:           {type: select_null, v: null, default_prob: 0.5, range: *cuffs}
      top_ruffle:     {type: float, v: 1.0, range: [1.0, 2.0]}
      cuff_len:       {type: float, v: 0.1, default_prob: 0.3, range: [0.05, 0.9]}
      skirt_fraction: {type: float, v: 0.5, range: [0.1, 0.9]}
      skirt_flare:    {type: float, v: 1.2, range: [1.0, 2.0]}
      skirt_ruffle:   {type: float, v: 1.0, range: [1.0, 1.5]}
