#include "shadowless/TransferFunction.h"
#include "shadowless/Limits.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace shadowless
{
namespace
{
template <typename P>
bool byX(const P& a, const P& b)
{
  return a.x < b.x;
}

std::vector<std::string> split(const std::string& text, char sep)
{
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(text);
  while (std::getline(in, cur, sep))
  {
    out.push_back(cur);
  }
  return out;
}

double parseNumber(const std::string& token, const std::string& what, const std::string& text)
{
  try
  {
    std::size_t used = 0;
    const double v = std::stod(token, &used);
    if (used != token.size())
    {
      throw std::invalid_argument(token);
    }
    return v;
  }
  catch (const std::exception&)
  {
    throw std::invalid_argument(
      what + " \"" + text + "\": \"" + token + "\" is not a number");
  }
}

/// The nodes as vtkPiecewiseFunction::AddPoint and vtkColorTransferFunction::AddRGBPoint
/// keep them (VTK 9.2, AllowDuplicateScalars off): sorted by x, a node at the x of an
/// earlier one replacing it. The CPU path and the mapper (VTK's own objects) thus agree.
template <typename P>
std::vector<P> effectiveNodes(const std::vector<P>& pts)
{
  std::vector<P> s = pts;
  std::stable_sort(s.begin(), s.end(), byX<P>);
  std::vector<P> out;
  out.reserve(s.size());
  for (const P& p : s)
  {
    // The stable sort keeps equal x in the order given: the last one is the one VTK keeps.
    if (!out.empty() && out.back().x == p.x)
    {
      out.back() = p;
    }
    else
    {
      out.push_back(p);
    }
  }
  return out;
}

std::uint64_t fnv(std::uint64_t h, const void* data, std::size_t n)
{
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i)
  {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

int nearestPowerOfTwo(int x)
{
  int p = 1;
  while (p < x && p < (1 << 30))
  {
    p <<= 1;
  }
  return p;
}

template <typename P>
int idealWidth(const std::vector<P>& pts, double r0, double r1)
{
  double minDist = -1.0;
  for (std::size_t i = 1; i < pts.size(); ++i)
  {
    const double d = pts[i].x - pts[i - 1].x;
    if (d > 0.0 && (minDist < 0.0 || d < minDist))
    {
      minDist = d;
    }
  }
  if (minDist <= 0.0)
  {
    return 0;
  }
  const double w = std::ceil((r1 - r0) / minDist);
  return w > limits::TransferTableWidthMax ? limits::TransferTableWidthMax : static_cast<int>(w);
}
} // namespace

int transferTableWidth(int idealSamples)
{
  const int clamped = std::min(std::max(idealSamples, 1), limits::TransferTableWidthMax);
  return std::max(1024, nearestPowerOfTwo(clamped));
}

namespace
{
void validateOpacityNodes(const std::vector<OpacityPoint>& nodes, const char* what)
{
  for (std::size_t i = 0; i < nodes.size(); ++i)
  {
    const auto& p = nodes[i];
    if (!std::isfinite(p.x) || !(p.a >= 0.0 && p.a <= 1.0))
    {
      std::ostringstream msg;
      msg << what << " point " << i << " (" << p.x << ", " << p.a
          << ") is invalid: the scalar must be finite and the opacity in [0, 1]";
      throw std::invalid_argument(msg.str());
    }
  }
}
} // namespace

void TransferFunction::validate() const
{
  if (!(std::isfinite(this->unitDistance) && this->unitDistance > 0.0))
  {
    std::ostringstream msg;
    msg << "scalar opacity unit distance is " << this->unitDistance
        << "; it must be finite and greater than 0";
    throw std::invalid_argument(msg.str());
  }
  for (std::size_t i = 0; i < this->opacity.size(); ++i)
  {
    const auto& p = this->opacity[i];
    if (!std::isfinite(p.x) || !(p.a >= 0.0 && p.a <= 1.0))
    {
      std::ostringstream msg;
      msg << "opacity point " << i << " (" << p.x << ", " << p.a
          << ") is invalid: the scalar must be finite and the opacity in [0, 1]";
      throw std::invalid_argument(msg.str());
    }
  }
  validateOpacityNodes(this->gradientOpacity, "gradient opacity");
  for (std::size_t i = 0; i < this->color.size(); ++i)
  {
    const auto& p = this->color[i];
    const bool ok = std::isfinite(p.x) && p.r >= 0.0 && p.r <= 1.0 && p.g >= 0.0 && p.g <= 1.0 &&
      p.b >= 0.0 && p.b <= 1.0;
    if (!ok)
    {
      std::ostringstream msg;
      msg << "colour point " << i << " (" << p.x << ", " << p.r << ", " << p.g << ", " << p.b
          << ") is invalid: the scalar must be finite and each channel in [0, 1]";
      throw std::invalid_argument(msg.str());
    }
  }
}

namespace
{
/// A piecewise-linear opacity function at x, clamped at its ends (VTK's Clamping on).
double piecewiseAt(const std::vector<OpacityPoint>& nodes, double x)
{
  if (nodes.empty() || !std::isfinite(x))
  {
    return 0.0;
  }
  const auto pts = effectiveNodes(nodes);
  if (x <= pts.front().x)
  {
    return pts.front().a;
  }
  if (x >= pts.back().x)
  {
    return pts.back().a;
  }
  for (std::size_t i = 1; i < pts.size(); ++i)
  {
    if (x <= pts[i].x)
    {
      const double d = pts[i].x - pts[i - 1].x;
      const double t = (x - pts[i - 1].x) / d; // d > 0: effectiveNodes are distinct
      return pts[i - 1].a + t * (pts[i].a - pts[i - 1].a);
    }
  }
  return pts.back().a;
}
} // namespace

double TransferFunction::opacityAt(double x) const
{
  return piecewiseAt(this->opacity, x);
}

glm::dvec3 TransferFunction::colorAt(double x) const
{
  if (this->color.empty())
  {
    return glm::dvec3(1.0);
  }
  if (!std::isfinite(x))
  {
    return glm::dvec3(0.0);
  }
  const auto pts = effectiveNodes(this->color);
  auto rgb = [](const ColorPoint& p) { return glm::dvec3(p.r, p.g, p.b); };
  if (x <= pts.front().x)
  {
    return rgb(pts.front());
  }
  if (x >= pts.back().x)
  {
    return rgb(pts.back());
  }
  for (std::size_t i = 1; i < pts.size(); ++i)
  {
    if (x <= pts[i].x)
    {
      const double d = pts[i].x - pts[i - 1].x;
      const double t = (x - pts[i - 1].x) / d; // d > 0: effectiveNodes are distinct
      return rgb(pts[i - 1]) + t * (rgb(pts[i]) - rgb(pts[i - 1]));
    }
  }
  return rgb(pts.back());
}

std::vector<OpacityPoint> TransferFunction::parseOpacity(const std::string& text)
{
  std::vector<OpacityPoint> out;
  for (const auto& item : split(text, ','))
  {
    const auto f = split(item, ':');
    if (f.size() != 2)
    {
      throw std::invalid_argument("opacity \"" + text + "\": item \"" + item +
        "\" must be scalar:opacity (e.g. \"-1000:0,300:0.5\")");
    }
    out.push_back({ parseNumber(f[0], "opacity", text), parseNumber(f[1], "opacity", text) });
  }
  if (out.empty())
  {
    throw std::invalid_argument("opacity \"" + text + "\" has no points");
  }
  TransferFunction tf;
  tf.opacity = out;
  tf.validate();
  return effectiveNodes(out);
}

std::vector<ColorPoint> TransferFunction::parseColor(const std::string& text)
{
  std::vector<ColorPoint> out;
  for (const auto& item : split(text, ','))
  {
    const auto f = split(item, ':');
    if (f.size() != 4)
    {
      throw std::invalid_argument("colour \"" + text + "\": item \"" + item +
        "\" must be scalar:r:g:b with r, g, b in [0, 1] (e.g. \"0:1:0.9:0.8\")");
    }
    out.push_back({ parseNumber(f[0], "colour", text), parseNumber(f[1], "colour", text),
      parseNumber(f[2], "colour", text), parseNumber(f[3], "colour", text) });
  }
  if (out.empty())
  {
    throw std::invalid_argument("colour \"" + text + "\" has no points");
  }
  TransferFunction tf;
  tf.color = out;
  tf.validate();
  return effectiveNodes(out);
}

TransferTable::TransferTable(const TransferFunction& tf, double r0, double r1, int width)
{
  tf.validate();
  if (!(std::isfinite(r0) && std::isfinite(r1)))
  {
    std::ostringstream msg;
    msg << "transfer-function range [" << r0 << ", " << r1 << "] must be finite";
    throw std::invalid_argument(msg.str());
  }
  if (r1 < r0)
  {
    std::swap(r0, r1);
  }
  r1 = widenConstantRange(r0, r1);
  if (width <= 0)
  {
    const int ideal = std::max(idealWidth(effectiveNodes(tf.opacity), r0, r1), idealWidth(effectiveNodes(tf.color), r0, r1));
    width = transferTableWidth(ideal);
  }
  if (width < 2 || width > limits::TransferTableWidthMax)
  {
    std::ostringstream msg;
    msg << "transfer-function table width " << width << " is outside [2, " << limits::TransferTableWidthMax << "]";
    throw std::invalid_argument(msg.str());
  }
  this->R0 = r0;
  this->R1 = r1;
  this->InvRange = 1.0 / (r1 - r0);
  this->UnitDistance = tf.unitDistance;
  this->Opacity.resize(width);
  this->Color.resize(3 * static_cast<std::size_t>(width));
  for (int i = 0; i < width; ++i)
  {
    const double x = r0 + i * (r1 - r0) / (width - 1);
    this->Opacity[i] = static_cast<float>(tf.opacityAt(x));
    const glm::dvec3 c = tf.colorAt(x);
    this->Color[3 * i + 0] = static_cast<float>(c.r);
    this->Color[3 * i + 1] = static_cast<float>(c.g);
    this->Color[3 * i + 2] = static_cast<float>(c.b);
  }
  if (!tf.gradientOpacity.empty())
  {
    this->Gradient = GradientOpacityTable(tf.gradientOpacity, r1 - r0);
  }
}

GradientOpacityTable::GradientOpacityTable(const std::vector<OpacityPoint>& nodes, double dataSpan, int width)
{
  validateOpacityNodes(nodes, "gradient opacity");
  this->MaxMagnitude = 0.25 * (dataSpan > 0.0 && std::isfinite(dataSpan) ? dataSpan : 1.0);
  if (width <= 0)
  {
    // VTK estimates the gradient table's width from the function over the data range
    // (vtkOpenGLVolumeLookupTable::ComputeIdealTextureSize), not over [0, M].
    width = transferTableWidth(idealWidth(effectiveNodes(nodes), 0.0, 4.0 * this->MaxMagnitude));
  }
  if (width < 2 || width > limits::TransferTableWidthMax)
  {
    std::ostringstream msg;
    msg << "gradient opacity table width " << width << " is outside [2, " << limits::TransferTableWidthMax << "]";
    throw std::invalid_argument(msg.str());
  }
  this->Values.resize(width);
  for (int i = 0; i < width; ++i)
  {
    this->Values[i] = nodes.empty() ? 1.0f : static_cast<float>(piecewiseAt(nodes, i * this->MaxMagnitude / (width - 1)));
  }
  this->finish();
}

GradientOpacityTable GradientOpacityTable::fromTable(std::vector<float> values, double dataSpan)
{
  if (values.size() < 2 || values.size() > static_cast<std::size_t>(limits::TransferTableWidthMax))
  {
    std::ostringstream msg;
    msg << "gradient opacity table has " << values.size() << " entries; it needs 2 to " << limits::TransferTableWidthMax;
    throw std::invalid_argument(msg.str());
  }
  GradientOpacityTable t;
  t.MaxMagnitude = 0.25 * (dataSpan > 0.0 && std::isfinite(dataSpan) ? dataSpan : 1.0);
  for (float& v : values)
  {
    v = std::isfinite(v) ? std::min(1.0f, std::max(0.0f, v)) : 0.0f;
  }
  t.Values = std::move(values);
  t.finish();
  return t;
}

void GradientOpacityTable::finish()
{
  this->Enabled = std::any_of(this->Values.begin(), this->Values.end(), [](float v) { return v != 1.0f; });
}

float GradientOpacityTable::factor(double magnitude, bool linear) const
{
  const int w = this->width();
  if (w == 0)
  {
    return 1.0f;
  }
  double m = magnitude / this->MaxMagnitude;
  m = m > 0.0 ? (m < 1.0 ? m : 1.0) : 0.0; // NaN reads as 0
  if (!linear)
  {
    const int i = static_cast<int>(std::floor(m * w));
    return this->Values[i < w - 1 ? i : w - 1];
  }
  const double x = texelCoordinate(m, w);
  const int i = static_cast<int>(x);
  const int j = i + 1 < w ? i + 1 : w - 1;
  const float f = static_cast<float>(x - i);
  return this->Values[i] + f * (this->Values[j] - this->Values[i]);
}

std::uint64_t GradientOpacityTable::hash(std::uint64_t h) const
{
  h = fnv(h, this->Values.data(), this->Values.size() * sizeof(float));
  return fnv(h, &this->MaxMagnitude, sizeof(double));
}

TransferTable TransferTable::fromTables(std::vector<float> opacity, std::vector<float> rgb, double r0,
  double r1, double unitDistance)
{
  const std::size_t w = opacity.size();
  if (w < 2 || w > static_cast<std::size_t>(limits::TransferTableWidthMax) || rgb.size() != 3 * w)
  {
    std::ostringstream msg;
    msg << "transfer tables have " << w << " opacity and " << rgb.size()
        << " colour entries; they need 2 to " << limits::TransferTableWidthMax << " opacity entries and three colour entries each";
    throw std::invalid_argument(msg.str());
  }
  if (!(std::isfinite(r0) && std::isfinite(r1)) || !(std::isfinite(unitDistance) && unitDistance > 0.0))
  {
    std::ostringstream msg;
    msg << "transfer tables: range [" << r0 << ", " << r1 << "] and unit distance " << unitDistance
        << " must be finite, the unit distance greater than 0";
    throw std::invalid_argument(msg.str());
  }
  if (r1 < r0)
  {
    std::swap(r0, r1);
  }
  if (r1 == r0)
  {
    r1 = r0 + std::max(1e-6, std::abs(r0) * 1e-6);
  }
  for (float& a : opacity)
  {
    a = std::isfinite(a) ? std::min(1.0f, std::max(0.0f, a)) : 0.0f;
  }
  for (float& c : rgb)
  {
    c = std::isfinite(c) ? std::min(1.0f, std::max(0.0f, c)) : 0.0f;
  }
  TransferTable t;
  t.R0 = r0;
  t.R1 = r1;
  t.InvRange = 1.0 / (r1 - r0);
  t.UnitDistance = unitDistance;
  t.Opacity = std::move(opacity);
  t.Color = std::move(rgb);
  return t;
}

int TransferTable::lookupIndex(double v, float& frac) const
{
  const double c = texelCoordinate((v - this->R0) * this->InvRange, this->width());
  const int i = static_cast<int>(c);
  frac = static_cast<float>(c - i);
  return i;
}

float TransferTable::opacity(double v) const
{
  if (!std::isfinite(v) || this->Opacity.empty())
  {
    return 0.0f;
  }
  float f;
  const int i = this->lookupIndex(v, f);
  const int j = std::min(i + 1, this->width() - 1);
  return this->Opacity[i] + f * (this->Opacity[j] - this->Opacity[i]);
}

glm::vec3 TransferTable::color(double v) const
{
  if (!std::isfinite(v) || this->Opacity.empty())
  {
    return glm::vec3(0.0f);
  }
  float f;
  const int i = this->lookupIndex(v, f);
  const int j = std::min(i + 1, this->width() - 1);
  const glm::vec3 a(Color[3 * i], Color[3 * i + 1], Color[3 * i + 2]);
  const glm::vec3 b(Color[3 * j], Color[3 * j + 1], Color[3 * j + 2]);
  return a + f * (b - a);
}

float TransferTable::stepOpacity(double v, double step) const
{
  const double a = this->opacity(v);
  if (a <= 0.0)
  {
    return 0.0f;
  }
  return static_cast<float>(1.0 - std::pow(1.0 - a, step / this->UnitDistance));
}

std::vector<float> TransferTable::correctedOpacityTable(double step) const
{
  std::vector<float> out(this->Opacity.size());
  const double e = step / this->UnitDistance;
  for (std::size_t i = 0; i < out.size(); ++i)
  {
    const double a = this->Opacity[i];
    out[i] = a > 0.0 ? static_cast<float>(1.0 - std::pow(1.0 - a, e)) : 0.0f;
  }
  return out;
}

std::uint64_t TransferTable::opacityHash() const
{
  std::uint64_t h = 1469598103934665603ull;
  h = fnv(h, this->Opacity.data(), this->Opacity.size() * sizeof(float));
  h = fnv(h, &this->R0, sizeof(double));
  h = fnv(h, &this->R1, sizeof(double));
  h = fnv(h, &this->UnitDistance, sizeof(double));
  // Only an enabled gradient opacity: a constant 1 (or none) leaves the hash, and so the
  // field key, as it was.
  return this->Gradient.enabled() ? this->Gradient.hash(h) : h;
}

std::uint64_t TransferTable::colorHash() const
{
  std::uint64_t h = 1469598103934665603ull;
  h = fnv(h, this->Color.data(), this->Color.size() * sizeof(float));
  h = fnv(h, &this->R0, sizeof(double));
  h = fnv(h, &this->R1, sizeof(double));
  return h;
}

bool TransferTable::fullyTransparent() const
{
  return std::all_of(this->Opacity.begin(), this->Opacity.end(), [](float a) { return a <= 0.0f; });
}

std::vector<std::string> presetNames()
{
  return { "ct-bone", "ct-skin", "ct-lung", "ct-soft-tissue", "mr-default" };
}

TransferFunction preset(const std::string& name, double dataMin, double dataMax)
{
  // Opacity is per millimetre (unit distance 1 mm); colours are albedos in [0, 1].
  TransferFunction tf;
  tf.unitDistance = 1.0;
  if (name == "ct-bone")
  {
    tf.opacity = { { -1024, 0.0 }, { 150, 0.0 }, { 300, 0.15 }, { 700, 0.6 }, { 3071, 0.9 } };
    tf.color = { { -1024, 0.3, 0.3, 0.3 }, { 150, 0.75, 0.45, 0.25 }, { 300, 0.95, 0.75, 0.5 },
      { 700, 1.0, 0.95, 0.85 }, { 3071, 1.0, 1.0, 1.0 } };
  }
  else if (name == "ct-skin")
  {
    tf.opacity = { { -1024, 0.0 }, { -600, 0.0 }, { -400, 0.1 }, { -100, 0.6 }, { 3071, 0.6 } };
    tf.color = { { -1024, 0.0, 0.0, 0.0 }, { -600, 0.75, 0.5, 0.4 }, { -300, 0.93, 0.75, 0.62 },
      { 200, 0.98, 0.85, 0.75 }, { 3071, 1.0, 1.0, 1.0 } };
  }
  else if (name == "ct-lung")
  {
    tf.opacity = { { -1024, 0.0 }, { -920, 0.0 }, { -800, 0.03 }, { -550, 0.03 }, { -450, 0.0 },
      { 150, 0.0 }, { 350, 0.3 }, { 3071, 0.6 } };
    tf.color = { { -1024, 0.9, 0.5, 0.45 }, { -800, 0.95, 0.6, 0.55 }, { -450, 0.9, 0.45, 0.4 },
      { 150, 0.9, 0.85, 0.75 }, { 3071, 1.0, 1.0, 1.0 } };
  }
  else if (name == "ct-soft-tissue")
  {
    tf.opacity = { { -1024, 0.0 }, { -150, 0.0 }, { 20, 0.08 }, { 100, 0.25 }, { 300, 0.5 },
      { 3071, 0.8 } };
    tf.color = { { -1024, 0.0, 0.0, 0.0 }, { -150, 0.55, 0.25, 0.15 }, { 40, 0.8, 0.35, 0.3 },
      { 150, 0.95, 0.7, 0.6 }, { 400, 1.0, 0.95, 0.85 }, { 3071, 1.0, 1.0, 1.0 } };
  }
  else if (name == "mr-default")
  {
    const double lo = dataMin;
    const double d = dataMax > dataMin ? dataMax - dataMin : 1.0;
    tf.opacity = { { lo, 0.0 }, { lo + 0.15 * d, 0.0 }, { lo + 0.4 * d, 0.1 }, { lo + d, 0.4 } };
    tf.color = { { lo, 0.0, 0.0, 0.0 }, { lo + 0.15 * d, 0.45, 0.4, 0.38 }, { lo + 0.5 * d, 0.85, 0.8, 0.75 },
      { lo + d, 1.0, 1.0, 1.0 } };
  }
  else
  {
    std::string known;
    for (const auto& n : presetNames())
    {
      known += (known.empty() ? "" : ", ") + n;
    }
    throw std::invalid_argument("unknown transfer-function preset '" + name + "'; known: " + known);
  }
  return tf;
}
} // namespace shadowless
