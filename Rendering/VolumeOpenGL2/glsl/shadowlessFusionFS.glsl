//VTK::System::Dec
// Shadowless fusion ray caster (Yuan et al. 2024, Eqs 13 to 16; algorithm.md 2.3).
// One fragment per pixel of the renderer's viewport. The whole ray loop is here and
// mirrors shadowless::renderFusion (Rendering/Core/FusionRayCaster.cpp) step for step:
// rays through pixel centres in dataset coordinates, the first sample one step inside
// the box, post-classification through the step-corrected TF table, the ambient field
// (Eq 13 or masked trilinear), the headlight 1 - A (Eq 14), the fusion (Eq 15) and
// premultiplied front-to-back compositing with early termination (Eq 16).

in vec2 texCoord;

uniform sampler3D in_scalars;    // raw scalar values (R32F), texel centres on the points
uniform sampler3D in_field;      // ambient field V, read with texelFetch
uniform sampler2D in_table;      // W x 1: rgb = colour, a = opacity of one step
uniform sampler2D in_depth;      // depth of the opaque geometry in this viewport
uniform sampler3D in_occupancy;  // per block of points: 1 if any opacity is possible

uniform mat4 in_ndcToData;       // NDC -> unrotated dataset coordinates
uniform vec2 in_viewportOrigin;  // pixels
uniform vec2 in_viewportSize;
uniform vec3 in_boxMin;          // ray domain: first to last point
uniform vec3 in_boxMax;
uniform vec3 in_dataOrigin;
uniform vec3 in_dataSpacing;
uniform vec3 in_dataDims;
uniform vec3 in_fieldOrigin;     // min corner of the field grid
uniform vec3 in_fieldSpacing;
uniform vec3 in_fieldDimsF;     // cells per axis (as float: VTK has no ivec3 setter)
uniform float in_r0;             // TF table range
uniform float in_invRange;
uniform float in_sampleDistance;
uniform float in_dim1;
uniform float in_dim2;
uniform float in_threshold;      // early termination
uniform float in_zeroThreshold;  // eps_z of Eq 13
uniform float in_invNorm;        // 1 / V_norm
uniform int in_mode;             // 0 fusion, 1 ambient only, 2 transmitted only, 3 plain DVR
uniform int in_interpolation;    // 0 Eq 13 (inverse distance), 1 masked trilinear, 2 trilinear
uniform int in_useField;         // 1: the ambient term reads in_field (the host's shadingReadsField, field bound)
uniform int in_useDepth;
uniform int in_numClipPlanes;
uniform vec4 in_clipPlanes[6];   // dataset coordinates: keep a x + b y + c z + d >= 0
uniform vec3 in_blockDimsF;      // blocks per axis
uniform float in_blockSize;      // points per block edge

//VTK::Output::Dec

// ---- Eq 13 and its alternatives on the 8 cell-centre corners around p -------------
float ambientAt(vec3 p)
{
  vec3 g = (p - in_fieldOrigin) / in_fieldSpacing - 0.5;
  vec3 g0 = floor(g);
  vec3 f = g - g0;
  ivec3 i0 = ivec3(g0);
  float L[8];
  for (int q = 0; q < 8; ++q)
  {
    ivec3 o = ivec3(q & 1, (q >> 1) & 1, (q >> 2) & 1);
    ivec3 idx = clamp(i0 + o, ivec3(0), ivec3(in_fieldDimsF + 0.5) - 1);
    L[q] = texelFetch(in_field, idx, 0).r;
  }
  float hmin = min(in_fieldSpacing.x, min(in_fieldSpacing.y, in_fieldSpacing.z));
  float num = 0.0;
  float den = 0.0;
  bool any = false;
  for (int q = 0; q < 8; ++q)
  {
    vec3 b = vec3(q & 1, (q >> 1) & 1, (q >> 2) & 1);
    vec3 w3 = mix(1.0 - f, f, b);
    float tw = w3.x * w3.y * w3.z;
    if (in_interpolation == 2)
    {
      num += tw * L[q];
      continue;
    }
    if (!(L[q] > in_zeroThreshold))
    {
      continue;
    }
    any = true;
    if (in_interpolation == 0)
    {
      float d = length((b - f) * in_fieldSpacing);
      if (d < 1e-6 * hmin)
      {
        return L[q];
      }
      num += L[q] / d;
      den += 1.0 / d;
    }
    else
    {
      num += tw * L[q];
      den += tw;
    }
  }
  if (in_interpolation == 2)
  {
    return num;
  }
  if (!any)
  {
    return 0.0;
  }
  if (in_interpolation == 1 && den <= 1e-12)
  {
    // On the face opposite every non-zero corner: the Eq 13 limit.
    num = 0.0;
    den = 0.0;
    for (int q = 0; q < 8; ++q)
    {
      if (L[q] > in_zeroThreshold)
      {
        vec3 b = vec3(q & 1, (q >> 1) & 1, (q >> 2) & 1);
        float d = max(length((b - f) * in_fieldSpacing), 1e-12);
        num += L[q] / d;
        den += 1.0 / d;
      }
    }
  }
  return den > 0.0 ? num / den : 0.0;
}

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

void main()
{
  // The ray through this pixel's centre, from the near to the far plane.
  vec2 ndc = 2.0 * (gl_FragCoord.xy - in_viewportOrigin) / in_viewportSize - 1.0;
  vec4 a4 = in_ndcToData * vec4(ndc, -1.0, 1.0);
  vec4 b4 = in_ndcToData * vec4(ndc, 1.0, 1.0);
  vec3 a = a4.xyz / a4.w;
  vec3 b = b4.xyz / b4.w;
  float tmax = length(b - a);
  vec3 dir = (b - a) / tmax;
  float t0;
  float t1;
  if (!intersectBox(a, dir, t0, t1) || t1 <= 0.0)
  {
    discard;
  }
  if (t0 < 0.0)
  {
    t0 = 1e-3 * tmax; // camera inside: start on the near plane, pushed in as VTK does
  }
  t1 = min(t1, tmax);
  for (int i = 0; i < in_numClipPlanes; ++i)
  {
    float f0 = dot(in_clipPlanes[i].xyz, a) + in_clipPlanes[i].w;
    float fd = dot(in_clipPlanes[i].xyz, dir);
    if (fd > 0.0)
    {
      t0 = max(t0, -f0 / fd);
    }
    else if (fd < 0.0)
    {
      t1 = min(t1, -f0 / fd);
    }
    else if (f0 < 0.0)
    {
      discard;
    }
  }
  if (in_useDepth == 1)
  {
    float dz = texture(in_depth, texCoord).r; // the quad spans the viewport
    if (dz < 1.0)
    {
      vec4 g4 = in_ndcToData * vec4(ndc, 2.0 * dz - 1.0, 1.0);
      t1 = min(t1, dot(g4.xyz / g4.w - a, dir));
    }
  }

  float dim1 = in_mode == 2 ? 0.0 : in_dim1;
  float dim2 = in_mode == 1 ? 0.0 : in_dim2;
  bool plain = in_mode == 3;
  bool useAmbient = in_useField == 1;

  vec3 C = vec3(0.0);
  float A = 0.0;
  int steps = int(ceil((t1 - t0) / in_sampleDistance)) + 1;
  for (int k = 1; k <= steps; ++k)
  {
    float t = t0 + float(k) * in_sampleDistance;
    if (t > t1)
    {
      break;
    }
    vec3 p = a + t * dir;
    // Empty-space skipping: in a block that cannot hold opacity, jump over the samples
    // still inside it (whole steps, so the samples taken are exactly those without it).
    vec3 c = (p - in_dataOrigin) / in_dataSpacing;
    ivec3 blk = clamp(ivec3(floor(c / in_blockSize)), ivec3(0), ivec3(in_blockDimsF + 0.5) - 1);
    if (texelFetch(in_occupancy, blk, 0).r < 0.5)
    {
      vec3 lo = in_dataOrigin + vec3(blk) * in_blockSize * in_dataSpacing;
      vec3 hi = lo + in_blockSize * in_dataSpacing;
      vec3 tt = (mix(lo, hi, step(0.0, dir)) - p) / dir;
      float texit = min(min(tt.x, tt.y), tt.z);
      k += max(0, int(floor(texit / in_sampleDistance - 1e-3)));
      continue;
    }
    float s = texture(in_scalars, ((p - in_dataOrigin) / in_dataSpacing + 0.5) / in_dataDims).r;
    if (isnan(s) || isinf(s))
    {
      continue; // NaN and Inf scalars are transparent
    }
    vec4 tf = texture(in_table, vec2((s - in_r0) * in_invRange, 0.5));
    float alpha = tf.a;
    if (!(alpha > 0.0))
    {
      continue;
    }
    vec3 rgb = clamp(tf.rgb, 0.0, 1.0);
    if (!plain)
    {
      float ambient = useAmbient ? ambientAt(p) * in_invNorm : 0.0; // Eq 13
      float transmitted = 1.0 - A;                                    // Eq 14
      rgb *= dim1 * ambient + dim2 * transmitted;                     // Eq 15
    }
    C += (1.0 - A) * alpha * rgb;                                     // Eq 16
    A += (1.0 - A) * alpha;
    if (A > in_threshold)
    {
      break;
    }
  }
  gl_FragData[0] = vec4(C, A);
}
