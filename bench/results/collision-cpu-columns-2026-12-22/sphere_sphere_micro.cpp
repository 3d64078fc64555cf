#include <chrono>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <vector>
typedef double V __attribute__((vector_size(64)));
typedef long long MI __attribute__((vector_size(64)));
static inline V splat(double x){ V v; for(int i=0;i<8;i++) v[i]=x; return v; }
static inline V sel(MI m, V a, V b){ return m ? a : b; }
static inline V vabs(V a){ return a < 0 ? -a : a; }
static inline V vmax(V a, V b){ return a > b ? a : b; }
static inline V vsqrt(V a){ return __builtin_ia32_sqrtpd512_mask(a, a, -1, 4); }
template<int MODE>
__attribute__((noinline)) void run(const double* bx,const double* by,const double* bz,const double* br, double ax_,double ay_,double az_,double ar_, int nblk, double* out, int stride){
  const V ax=splat(ax_), ay=splat(ay_), az=splat(az_), ra=splat(ar_);
  for(int k=0;k<nblk;k++){
    V x,y,z,r; std::memcpy(&x,bx+8*k,64); std::memcpy(&y,by+8*k,64); std::memcpy(&z,bz+8*k,64); std::memcpy(&r,br+8*k,64);
    V dx=x-ax, dy=y-ay, dz=z-az;
    V sq=(dx*dx+dy*dy)+dz*dz;
    V ma=vmax(vmax(vabs(ax),vabs(ay)),vabs(az)), mb=vmax(vmax(vabs(x),vabs(y)),vabs(z));
    V tol=splat(16*2.2e-16)*(ma+mb);
    MI coinc = ~(sq > splat(2.2e-308)) | ~(sq > tol*tol);
    V len = vsqrt(sq);
    V inv = MODE==1 ? len*splat(0.5) : splat(1.0)/len;
    V nx=sel(coinc,splat(0),inv*dx), ny=sel(coinc,splat(0),inv*dy), nz=sel(coinc,splat(1),inv*dz);
    V d=sel(coinc,splat(0),len)-ra-r;
    V pax=ax+ra*nx, pay=ay+ra*ny, paz=az+ra*nz;
    V bxx=sel(coinc,ax,x), byy=sel(coinc,ay,y), bzz=sel(coinc,az,z);
    V pbx=bxx-r*nx, pby=byy-r*ny, pbz=bzz-r*nz;
    V f[10]={d,pax,pay,paz,pbx,pby,pbz,nx,ny,nz};
    for(int c=0;c<10;c++) std::memcpy(out+c*stride+8*k,&f[c],64);
  }
}
int main(){
  const int nblk=NBLK;
  std::vector<double> b(4*8*nblk); for(size_t i=0;i<b.size();i++) b[i]=std::sin(i*0.37)*0.5+ (i%4==3?0.6:0);
  std::vector<double> out(10*8*nblk+64);
  double* o=out.data();
  for(int mode=0;mode<2;mode++) for(int rep=0;rep<3;rep++){
    auto t0=std::chrono::steady_clock::now();
    int calls=200*4096/nblk;
    for(int c=0;c<calls;c++){
      if(mode==0) run<0>(b.data(),b.data()+8*nblk,b.data()+16*nblk,b.data()+24*nblk,0.1,0.2,0.3,0.1,nblk,o,8*nblk);
      else run<1>(b.data(),b.data()+8*nblk,b.data()+16*nblk,b.data()+24*nblk,0.1,0.2,0.3,0.1,nblk,o,8*nblk);
    }
    double s=std::chrono::duration<double>(std::chrono::steady_clock::now()-t0).count();
    std::printf("mode %d: %.3e pairs/s (%.2f ns/pair)\n", mode, calls*8.0*nblk/s, s/(calls*8.0*nblk)*1e9);
  }
}
