//VTK::System::Dec
//SHADOWLESS::Constants::Dec
// Shadowless fusion ray caster (Yuan et al. 2024, Eqs 13 to 16; algorithm.md 2.3).
// One fragment per pixel of the renderer's viewport. The whole ray loop is here and
// mirrors shadowless::renderFusion (Rendering/Core/FusionRayCaster.cpp) step for step:
// rays through pixel centres in dataset coordinates, the first sample one step inside
// the box, post-classification through the step-corrected TF table, the ambient field
// (Eq 13, or masked trilinear in one filtered fetch), the headlight 1 - A (Eq 14), the
// fusion (Eq 15) and premultiplied front-to-back compositing with early termination
// (Eq 16).
//
// main() is one loop over the samples of a ray; each step it calls the hooks below,
// each with the uniforms it reads: entryExit, emptySteps, classify, shade (ambientAt,
// the transmitted light) and composite. Every uniform is set by
// shadowless::buildFusionPass (Rendering/Core/FusionPass.cpp) for both hosts, and the
// constants above (SHADING_*, AMBIENT_*, MAX_CLIP_PLANES) come from the core's enums
// (shadowless::fusionShaderSource); Testing/Core/TestFusionPass checks both lists.

in vec2 texCoord;

// ---- Entry and exit: the ray through the pixel's centre, cut to the volume ---------
uniform mat4 in_ndcToData;       // NDC -> unrotated dataset coordinates
uniform vec2 in_viewportOrigin;  // pixels
uniform vec2 in_viewportSize;
uniform vec3 in_boxMin;          // ray domain: first to last point
uniform vec3 in_boxMax;
uniform int in_numClipPlanes;
uniform vec4 in_clipPlanes[MAX_CLIP_PLANES]; // dataset coordinates: keep a x + b y + c z + d >= 0
uniform sampler2D in_depth;      // depth of the opaque geometry in this viewport
uniform float in_sampleDistance; // dataset units between samples

struct Ray
{
  vec3 origin; // on the near plane
  vec3 dir;    // unit length
  float t0;    // the segment to sample, distances from origin
  float t1;
};

bool intersectBox(vec3 o, vec3 d, out float t0, out float t1)
{
  vec3 inv = 1.0 / d;
  vec3 ta = (in_boxMin - o) * inv;
  vec3 tb = (in_boxMax - o) * inv;
  vec3 tmin = min(ta, tb);
  vec3 tmax = max(ta, tb);
  t0 = max(max(tmin.x, tmin.y), tmin.z);
  t1 = min(min(tmax.x, tmax.y), tmax.z);
  return t1 > t0;
}

// Keeps the side of each clipping plane its normal points to; false when the ray runs
// parallel to a plane on its cut side.
bool clipRay(vec3 a, inout Ray ray)
{
  for (int i = 0; i < in_numClipPlanes; ++i)
  {
    float f0 = dot(in_clipPlanes[i].xyz, a) + in_clipPlanes[i].w;
    float fd = dot(in_clipPlanes[i].xyz, ray.dir);
    if (fd > 0.0)
    {
      ray.t0 = max(ray.t0, -f0 / fd);
    }
    else if (fd < 0.0)
    {
      ray.t1 = min(ray.t1, -f0 / fd);
    }
    else if (f0 < 0.0)
    {
      return false;
    }
  }
  return true;
}

// The ray from the near to the far plane, cut to the box, the clipping planes and the
// opaque geometry; false when it misses the volume (the fragment is discarded).
bool entryExit(out Ray ray)
{
  vec2 ndc = 2.0 * (gl_FragCoord.xy - in_viewportOrigin) / in_viewportSize - 1.0;
  vec4 a4 = in_ndcToData * vec4(ndc, -1.0, 1.0);
  vec4 b4 = in_ndcToData * vec4(ndc, 1.0, 1.0);
  vec3 a = a4.xyz / a4.w;
  vec3 b = b4.xyz / b4.w;
  float tmax = length(b - a);
  ray.origin = a;
  ray.dir = (b - a) / tmax;
  if (!intersectBox(a, ray.dir, ray.t0, ray.t1) || ray.t1 <= 0.0)
  {
    return false;
  }
  if (ray.t0 < 0.0)
  {
    ray.t0 = 1e-3 * tmax; // camera inside: start on the near plane, pushed in as VTK does
  }
  ray.t1 = min(ray.t1, tmax);
  if (!clipRay(a, ray))
  {
    return false;
  }
  float dz = texture(in_depth, texCoord).r; // the quad spans the viewport
  if (dz < 1.0)
  {
    vec4 g4 = in_ndcToData * vec4(ndc, 2.0 * dz - 1.0, 1.0);
    ray.t1 = min(ray.t1, dot(g4.xyz / g4.w - a, ray.dir));
  }
  return true;
}

// ---- Cropping: vtkVolumeMapper's 27 regions, as vtkOpenGLGPUVolumeRayCastMapper ------
uniform int in_cropping;         // 1: skip the samples of the regions in_cropFlags leaves out
uniform vec3 in_cropLo;          // dataset coordinates: the lower plane of each axis
uniform vec3 in_cropHi;          // the upper plane of each axis
uniform int in_cropFlags;        // bit r kept, r = rx + 3 ry + 9 rz (shadowless::CropRegion)

bool cropKeeps(vec3 p)
{
  if (in_cropping == 0)
  {
    return true;
  }
  // Per axis 0 below lo, 1 in [lo, hi), 2 from hi on; a lo above hi (a flipped axis) has
  // no 1, as in VTK's computeRegionCoord and shadowless::CropRegion::region.
  int region = 0;
  int scale = 1;
  for (int a = 0; a < 3; ++a)
  {
    region += scale * (p[a] < in_cropLo[a] ? 0 : (p[a] < in_cropHi[a] ? 1 : 2));
    scale *= 3;
  }
  return ((in_cropFlags >> region) & 1) != 0;
}

// ---- The volume's grid ------------------------------------------------------------
uniform vec3 in_dataOrigin;
uniform vec3 in_dataSpacing;
uniform vec3 in_dataDims;

// ---- Empty-space skipping ------------------------------------------------------------
uniform sampler3D in_occupancy;  // per block of points: 1 if any opacity is possible
uniform vec3 in_blockDimsF;      // blocks per axis
uniform float in_blockSize;      // points per block edge

// In a block that cannot hold opacity, the steps still inside it, to jump over (whole
// steps, so the samples taken are exactly those without skipping); -1 in any other.
int emptySteps(vec3 p, vec3 dir)
{
  vec3 c = (p - in_dataOrigin) / in_dataSpacing;
  ivec3 blk = clamp(ivec3(floor(c / in_blockSize)), ivec3(0), ivec3(in_blockDimsF + 0.5) - 1);
  if (!(texelFetch(in_occupancy, blk, 0).r < 0.5))
  {
    return -1;
  }
  vec3 lo = in_dataOrigin + vec3(blk) * in_blockSize * in_dataSpacing;
  vec3 hi = lo + in_blockSize * in_dataSpacing;
  vec3 tt = (mix(lo, hi, step(0.0, dir)) - p) / dir;
  float texit = min(min(tt.x, tt.y), tt.z);
  return max(0, int(floor(texit / in_sampleDistance - 1e-3)));
}

// ---- Classification: post-classification, texel-centre lookups --------------------
uniform sampler3D in_scalars;    // raw scalar values (R32F), texel centres on the points
uniform sampler2D in_table;      // W x 1: rgb = colour, a = opacity of one step
uniform float in_r0;             // TF table range
uniform float in_invRange;

float scalarAt(vec3 p)
{
  return texture(in_scalars, ((p - in_dataOrigin) / in_dataSpacing + 0.5) / in_dataDims).r;
}

// vtkVolumeProperty's gradient opacity as VTK's computeGradient and computeGradientOpacity
// apply it (shadowless/GradientOpacity.h, gradientOpacityAt in the CPU caster).
uniform int in_gradientOpacity;     // 1: the step opacity is multiplied by the gradient opacity
uniform sampler2D in_gradientTable; // W x 1: the factor over the normalised magnitude m / M
uniform vec3 in_gradientOffset;     // dataset units: VTK's fetch offsets (GradientStencil)
uniform vec3 in_gradientWeight;     // avgSpacing / (2 spacing_a) / M; 0 on an axis of one point

float gradientOpacityAt(vec3 p)
{
  vec3 d = vec3(0.0);
  for (int a = 0; a < 3; ++a)
  {
    if (in_gradientWeight[a] > 0.0)
    {
      vec3 o = vec3(0.0);
      o[a] = in_gradientOffset[a];
      d[a] = (scalarAt(p + o) - scalarAt(p - o)) * in_gradientWeight[a];
    }
  }
  float m = length(d);
  m = isnan(m) ? 0.0 : clamp(m, 0.0, 1.0);
  return texture(in_gradientTable, vec2(m, 0.5)).r;
}

// The table's colour and step opacity at p (times the gradient opacity when there is
// one); false for a transparent sample (a NaN or Inf scalar, or no opacity).
bool classify(vec3 p, out vec4 tf)
{
  float s = texture(in_scalars, ((p - in_dataOrigin) / in_dataSpacing + 0.5) / in_dataDims).r;
  if (isnan(s) || isinf(s))
  {
    return false;
  }
  tf = texture(in_table, vec2((s - in_r0) * in_invRange, 0.5));
  if (tf.a > 0.0 && in_gradientOpacity == 1)
  {
    tf.a *= gradientOpacityAt(p);
  }
  return tf.a > 0.0;
}

// ---- Ambient lookup: Eq 13 and its alternatives on the 8 cell-centre corners -------
// in_field holds V (R, nearest, read with texelFetch) for AMBIENT_INVERSE_DISTANCE and
// AMBIENT_TRILINEAR; for AMBIENT_MASKED_TRILINEAR it holds (V m, m), m = V > eps_z
// (RG, linear: shadowless::maskedFieldTexels), whose filtered ratio is masked trilinear.
uniform sampler3D in_field;      // ambient field, as above
uniform vec3 in_fieldOrigin;     // min corner of the field grid
uniform vec3 in_fieldSpacing;
uniform vec3 in_fieldDimsF;      // cells per axis (as float: VTK has no ivec3 setter)
uniform int in_interpolation;    // AMBIENT_INVERSE_DISTANCE, AMBIENT_MASKED_TRILINEAR or AMBIENT_TRILINEAR
uniform float in_zeroThreshold;  // eps_z of Eq 13
uniform float in_invNorm;        // 1 / V_norm

vec3 cornerOffset(int q)
{
  return vec3(q & 1, (q >> 1) & 1, (q >> 2) & 1);
}

float trilinearAt(float L[8], vec3 f)
{
  float num = 0.0;
  for (int q = 0; q < 8; ++q)
  {
    vec3 w3 = mix(1.0 - f, f, cornerOffset(q));
    float tw = w3.x * w3.y * w3.z;
    num += tw * L[q];
  }
  return num;
}

// Eq 13: inverse-distance weights over the non-zero corners; a corner at p gives its value.
float inverseDistanceAt(float L[8], vec3 f)
{
  float hmin = min(in_fieldSpacing.x, min(in_fieldSpacing.y, in_fieldSpacing.z));
  float num = 0.0;
  float den = 0.0;
  for (int q = 0; q < 8; ++q)
  {
    if (!(L[q] > in_zeroThreshold))
    {
      continue;
    }
    float d = length((cornerOffset(q) - f) * in_fieldSpacing);
    if (d < 1e-6 * hmin)
    {
      return L[q];
    }
    num += L[q] / d;
    den += 1.0 / d;
  }
  return den > 0.0 ? num / den : 0.0;
}

// The Eq 13 limit on the face of the lattice cell opposite every non-zero corner, where
// their trilinear weights vanish (L: the corners' V m, zero where m is 0).
float faceLimitAt(float L[8], vec3 f)
{
  float num = 0.0;
  float den = 0.0;
  for (int q = 0; q < 8; ++q)
  {
    if (L[q] > in_zeroThreshold)
    {
      float d = max(length((cornerOffset(q) - f) * in_fieldSpacing), 1e-12);
      num += L[q] / d;
      den += 1.0 / d;
    }
  }
  return den > 0.0 ? num / den : 0.0;
}

// The 8 cell centres around continuous cell index g (clamped to the grid), channel r.
void cornersAt(vec3 g, out float L[8], out vec3 f)
{
  vec3 g0 = floor(g);
  f = g - g0;
  ivec3 i0 = ivec3(g0);
  for (int q = 0; q < 8; ++q)
  {
    ivec3 idx = clamp(i0 + ivec3(cornerOffset(q)), ivec3(0), ivec3(in_fieldDimsF + 0.5) - 1);
    L[q] = texelFetch(in_field, idx, 0).r;
  }
}

// Trilinear weights over the non-zero corners, renormalised: one linear fetch of
// (V m, m), the texture unit's weights (texel centres at (g + 0.5) / dims, clamped to
// the edge as cornersAt clamps), num / den; on the opposite face (den 0) the Eq 13 limit.
float maskedTrilinearAt(vec3 p, vec3 g)
{
  vec2 vm = texture(in_field, (p - in_fieldOrigin) / (in_fieldSpacing * in_fieldDimsF)).rg;
  if (vm.g > 1e-12)
  {
    return vm.r / vm.g;
  }
  float L[8];
  vec3 f;
  cornersAt(g, L, f);
  return faceLimitAt(L, f);
}

// V at dataset point p, from the 8 cell centres around it (clamped to the grid).
float ambientAt(vec3 p)
{
  vec3 g = (p - in_fieldOrigin) / in_fieldSpacing - 0.5;
  if (in_interpolation == AMBIENT_MASKED_TRILINEAR)
  {
    return maskedTrilinearAt(p, g);
  }
  float L[8];
  vec3 f;
  cornersAt(g, L, f);
  if (in_interpolation == AMBIENT_TRILINEAR)
  {
    return trilinearAt(L, f);
  }
  return inverseDistanceAt(L, f);
}

// ---- Shading: the fusion of the ambient and the transmitted light (Eqs 13 to 15) ----
uniform int in_mode;             // SHADING_FUSION, _AMBIENT_ONLY, _TRANSMITTED_ONLY or _PLAIN_DVR
uniform float in_dim1;           // weight of the ambient light
uniform float in_dim2;           // weight of the transmitted light
uniform int in_useField;         // 1: the ambient term reads in_field (the host's shadingReadsField, field bound)

struct Fusion
{
  float dim1;      // the weights after the shading mode
  float dim2;
  bool plain;      // emission-absorption only
  bool useAmbient; // whether ambientAt is read (in_useField)
};

Fusion fusionWeights()
{
  Fusion w;
  w.dim1 = in_mode == SHADING_TRANSMITTED_ONLY ? 0.0 : in_dim1;
  w.dim2 = in_mode == SHADING_AMBIENT_ONLY ? 0.0 : in_dim2;
  w.plain = in_mode == SHADING_PLAIN_DVR;
  w.useAmbient = in_useField == 1;
  return w;
}

// ---- Key lights and the transmitted readings (Rendering/Core/shadowless/KeyLights.h) --
uniform int in_numKeyLights;
uniform vec4 in_keyLightDir[MAX_KEY_LIGHTS];   // xyz: dataset, towards the light; w = 1: headlight
uniform vec4 in_keyLightColor[MAX_KEY_LIGHTS]; // rgb: colour x intensity
uniform sampler3D in_shadow0;                  // the lights' shadow volumes (transmittance)
uniform sampler3D in_shadow1;
uniform sampler3D in_shadow2;
uniform sampler3D in_shadow3;
uniform sampler3D in_shadow4;
uniform sampler3D in_shadow5;
uniform vec4 in_shadowOrigin[MAX_KEY_LIGHTS];  // xyz: each shadow grid's min corner
uniform vec4 in_shadowExtent[MAX_KEY_LIGHTS];  // xyz: its size (spacing x cells)
uniform int in_shade;                          // vtkVolumeProperty Shade
uniform float in_ambientK;
uniform float in_diffuseK;
uniform float in_specularK;
uniform float in_specularPower;
uniform int in_transmitted;                    // TRANSMITTED_HEADLIGHT, _SCHLICK or _LAMBERT
uniform float in_tau0;                         // interface weight g = smoothstep(tau0, tau1, |grad s|)
uniform float in_tau1;

struct Surface
{
  vec3 normal;    // unit scalar gradient
  bool hasNormal; // false where the gradient is zero or not finite
  float weight;   // the interface weight g
};

// Central differences one point spacing apart (scalarGradient in the CPU caster).
Surface surfaceAt(vec3 p)
{
  vec3 g;
  for (int a = 0; a < 3; ++a)
  {
    vec3 o = vec3(0.0);
    o[a] = in_dataSpacing[a];
    g[a] = (scalarAt(p + o) - scalarAt(p - o)) / (2.0 * in_dataSpacing[a]);
  }
  Surface s;
  float m = length(g);
  s.hasNormal = !(isnan(m) || isinf(m)) && m > 0.0;
  s.normal = s.hasNormal ? g / m : vec3(0.0);
  s.weight = (s.hasNormal && in_tau1 > in_tau0) ? smoothstep(in_tau0, in_tau1, m) : 0.0;
  return s;
}

bool needsSurface(Fusion w)
{
  return (in_numKeyLights > 0 && in_shade == 1) || (w.dim2 > 0.0 && in_transmitted != TRANSMITTED_HEADLIGHT);
}

// What the reading multiplies 1 - A by (transmittedFactor).
float transmittedFactor(Surface s, vec3 toEye)
{
  if (in_transmitted == TRANSMITTED_HEADLIGHT)
  {
    return 1.0;
  }
  float c = s.hasNormal ? min(abs(dot(s.normal, toEye)), 1.0) : 1.0;
  if (in_transmitted == TRANSMITTED_LAMBERT)
  {
    return c;
  }
  float m = 1.0 - c;
  return 1.0 - s.weight * (m * m * m * m * m);
}

float shadowAt(int l, vec3 p)
{
  vec3 tc = (p - in_shadowOrigin[l].xyz) / in_shadowExtent[l].xyz;
  if (l == 0) return texture(in_shadow0, tc).r;
  if (l == 1) return texture(in_shadow1, tc).r;
  if (l == 2) return texture(in_shadow2, tc).r;
  if (l == 3) return texture(in_shadow3, tc).r;
  if (l == 4) return texture(in_shadow4, tc).r;
  return texture(in_shadow5, tc).r;
}

// sum_l col_l T_l s_l, and the specular sum_l col_l T_l spec_l (keyLightResponse).
vec3 keyLights(vec3 p, float A, Surface s, vec3 toEye, inout vec3 specular)
{
  vec3 sum = vec3(0.0);
  for (int l = 0; l < in_numKeyLights; ++l)
  {
    bool head = in_keyLightDir[l].w > 0.5;
    float T = head ? 1.0 - A : shadowAt(l, p);
    vec3 toLight = head ? toEye : in_keyLightDir[l].xyz;
    float diffuse = 1.0;
    float spec = 0.0;
    if (in_shade == 1)
    {
      diffuse = in_ambientK + in_diffuseK;
      if (s.hasNormal)
      {
        diffuse = in_ambientK + in_diffuseK * abs(dot(s.normal, toLight));
        vec3 h = toLight + toEye;
        float hl = length(h);
        if (in_specularK > 0.0 && hl > 1e-12)
        {
          spec = in_specularK * pow(min(abs(dot(s.normal, h / hl)), 1.0), in_specularPower);
        }
      }
    }
    sum += in_keyLightColor[l].rgb * (T * diffuse);
    specular += in_keyLightColor[l].rgb * (T * spec);
  }
  return sum;
}

// The sample's colour rgb at p lit by the fusion, A being the opacity in front of it.
vec3 shade(vec3 rgb, vec3 p, float A, Fusion w, vec3 toEye)
{
  if (w.plain)
  {
    return rgb;
  }
  float ambient = w.useAmbient ? ambientAt(p) * in_invNorm : 0.0; // Eq 13
  Surface s;
  s.hasNormal = false;
  s.normal = vec3(0.0);
  s.weight = 0.0;
  if (needsSurface(w))
  {
    s = surfaceAt(p);
  }
  float transmitted = (1.0 - A) * transmittedFactor(s, toEye);     // Eq 14, as read
  vec3 specular = vec3(0.0);
  vec3 keys = in_numKeyLights > 0 ? keyLights(p, A, s, toEye, specular) : vec3(0.0);
  return rgb * (w.dim1 * ambient + w.dim2 * transmitted + keys) + specular; // Eq 15 with key lights
}

// ---- Compositing: premultiplied front to back (Eq 16) -----------------------------
uniform float in_threshold;      // early termination
uniform int in_clampToAlpha;     // 1: colour <= opacity (hosts compositing 8-bit images)

void composite(vec3 rgb, float alpha, inout vec3 C, inout float A)
{
  C += (1.0 - A) * alpha * rgb;
  A += (1.0 - A) * alpha;
}

// ---- Exposure: one scale on the ray's colour, before the background -----------------
uniform float in_exposure;       // effectiveExposure: 1 in plain DVR

// C premultiplied: scaling it leaves A, and so the background's share 1 - A, unchanged.
vec3 expose(vec3 C)
{
  return in_exposure * C;
}

//VTK::Output::Dec

void main()
{
  Ray ray;
  if (!entryExit(ray))
  {
    discard;
  }
  Fusion w = fusionWeights();
  vec3 C = vec3(0.0);
  float A = 0.0;
  int steps = int(ceil((ray.t1 - ray.t0) / in_sampleDistance)) + 1;
  for (int k = 1; k <= steps; ++k)
  {
    float t = ray.t0 + float(k) * in_sampleDistance;
    if (t > ray.t1)
    {
      break;
    }
    vec3 p = ray.origin + t * ray.dir;
    int skip = emptySteps(p, ray.dir);
    if (skip >= 0)
    {
      k += skip;
      continue;
    }
    vec4 tf;
    if (!cropKeeps(p) || !classify(p, tf))
    {
      continue;
    }
    composite(shade(clamp(tf.rgb, 0.0, 1.0), p, A, w, -ray.dir), tf.a, C, A);
    if (A > in_threshold)
    {
      break;
    }
  }
  C = expose(C);
  if (in_clampToAlpha == 1)
  {
    C = min(C, vec3(A)); // valid premultiplied colour for 8-bit compositing
  }
  gl_FragData[0] = vec4(C, A);
}
