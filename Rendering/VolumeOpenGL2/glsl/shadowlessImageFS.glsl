//VTK::System::Dec
// Draws the CPU reference image (premultiplied RGBA) over the viewport.
in vec2 texCoord;
uniform sampler2D in_image;
//VTK::Output::Dec
void main()
{
  gl_FragData[0] = texture(in_image, texCoord);
}
